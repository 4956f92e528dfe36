"""ZDP trajectory optimisation on plain arrays: bounds, smoothness, speed, cut jumps, infeasibility."""

from itertools import pairwise

import numpy as np
import pytest

from comfortkit.repositioning.zdp import TrajectoryInput, TrajectorySettings, disparity_scale, plan_trajectory

N, FPS = 960, 24.0
PCT = N / 100.0
SKY = dict(front_max_pct=1.0, behind_max_pct=2.0, total_max_pct=3.0)


def clip(medians, spans=(-12.0, 10.0), frames_per_shot=48, step=1):
    """Analysed frames (every ``step``-th) of shots with the given median(s) px; ``medians[i]`` may be (start, end)."""
    frame, shot, median = [], [], []
    for number, m in enumerate(medians, start=1):
        start, end = (m, m) if np.isscalar(m) else m
        f = np.arange(0, frames_per_shot, step)
        frame.append(f + (number - 1) * frames_per_shot)
        shot.append(np.full(len(f), number))
        median.append(start + (end - start) * f / (frames_per_shot - 1))
    frame, shot, median = map(np.concatenate, (frame, shot, median))
    return TrajectoryInput(
        frame, shot, median + spans[0], median + spans[1], median, frames_per_shot * len(medians), FPS, N
    )


def test_constant_shot_gets_the_least_constant_shift_that_fits():
    plan = plan_trajectory(clip([20.0]), TrajectorySettings(**SKY, margin_pct=0.0))
    # hi = 30 px must come down to the 9.6 px front limit: Δ = 20.4 everywhere, nothing more
    assert np.allclose(plan.shift_px, 20.4, atol=1e-6)
    assert plan.violation_px.max() < 1e-6 and plan.feasible.all()


def test_margin_keeps_frames_inside_by_the_margin():
    plan = plan_trajectory(clip([20.0]), TrajectorySettings(**SKY, margin_pct=0.1))
    assert np.allclose(plan.hi_after_px, 0.9 * PCT, atol=1e-6)


def test_drifting_shot_respects_the_speed_limit_and_stays_in_budget():
    settings = TrajectorySettings(**SKY, max_speed_pct_per_s=1.0)
    plan = plan_trajectory(clip([(10.0, -10.0)]), settings)
    speed_px = 1.0 * PCT / FPS
    assert np.abs(np.diff(plan.shift_px)).max() <= speed_px + 1e-6
    assert plan.violation_px.max() < 1e-6
    # bounds force motion, so the path is not constant
    assert np.ptp(plan.shift_px) > 5.0


def test_speed_limit_wins_over_bounds_and_the_violation_is_reported():
    settings = TrajectorySettings(**SKY, max_speed_pct_per_s=0.25)
    plan = plan_trajectory(clip([(20.0, -30.0)]), settings)
    assert np.abs(np.diff(plan.shift_px)).max() <= 0.25 * PCT / FPS + 1e-6
    assert plan.feasible.all() and plan.violation_px.max() > 1.0


def test_smoothness_penalties_remove_jitter():
    data = clip([0.0], spans=(-5.0, 5.0))
    rng = np.random.default_rng(3)
    noise = rng.normal(0, 0.5, len(data.frame))
    noisy = TrajectoryInput(
        data.frame, data.shot, data.lo_px + noise, data.hi_px + noise, data.median_px + noise, data.frame_count, FPS, N
    )
    plan = plan_trajectory(noisy, TrajectorySettings(**SKY, goal="median"))
    assert np.abs(np.diff(plan.shift_px)).max() < 1e-6  # L1 smoothing: one constant shift for the shot
    assert abs(plan.shift_px[0] - np.median(noisy.median_px)) < 0.6


def test_cut_jump_is_limited_when_the_bounds_allow():
    # both shots are comfortable as they are, but their medians are 20 px (2.1 %W) apart
    settings = TrajectorySettings(**SKY, max_cut_jump_pct=1.0)
    plan = plan_trajectory(clip([5.0, -15.0], spans=(-3.0, 3.0)), settings)
    cut = np.flatnonzero(np.diff(plan.sample_shot))[0]
    jump = plan.median_after_px[cut + 1] - plan.median_after_px[cut]
    assert abs(jump) <= 1.0 * PCT + 1e-6
    assert plan.violation_px.max() < 1e-6
    unlimited = plan_trajectory(
        clip([5.0, -15.0], spans=(-3.0, 3.0)), TrajectorySettings(**SKY, max_cut_jump_pct=np.inf)
    )
    assert abs(unlimited.median_after_px[cut + 1] - unlimited.median_after_px[cut]) > 19.0


def test_bounds_win_over_the_cut_jump_limit():
    # ranges 27 px wide (budget 28.8): each shot has 1.8 px of freedom, the medians are 40 px apart
    settings = TrajectorySettings(**SKY, max_cut_jump_pct=0.5, margin_pct=0.0)
    plan = plan_trajectory(clip([30.0, -10.0], spans=(-15.0, 12.0)), settings)
    assert plan.violation_px.max() < 1e-6


def test_infeasible_frames_are_reported_with_their_excess():
    plan = plan_trajectory(clip([0.0], spans=(-20.0, 20.0)), TrajectorySettings(**SKY, margin_pct=0.0))
    assert not plan.feasible.any()
    assert np.allclose(plan.excess_px, 40.0 - 3.0 * PCT)
    assert np.allclose(plan.violation_px, plan.excess_px, atol=1e-6)  # the violation is the least possible
    assert (plan.lo_after_px >= -2.0 * PCT - 1e-6).all()  # the overflow goes in front, not towards divergence


def test_sparse_analysis_is_interpolated_to_every_frame():
    data = clip([(10.0, -20.0), 0.0], step=6)
    plan = plan_trajectory(data, TrajectorySettings(**SKY, max_speed_pct_per_s=2.0))
    assert len(plan.shift_px) == data.frame_count == len(plan.shot)
    shift = plan.shift_px
    for (a, shot_a), (b, shot_b) in pairwise(zip(data.frame, data.shot)):  # a straight line between analysed frames
        if shot_a == shot_b:
            assert np.allclose(shift[a : b + 1], shift[a] + (shift[b] - shift[a]) * np.arange(b - a + 1) / (b - a))
    assert np.allclose(shift[42:48], shift[42]) and np.allclose(shift[90:96], shift[90])  # held after a shot's last
    first = plan.shot == 1
    assert np.abs(np.diff(plan.shift_px[first])).max() <= 2.0 * PCT / FPS + 1e-6
    assert list(np.unique(plan.shot)) == [1, 2]


def test_median_goal_puts_the_median_on_the_screen():
    plan = plan_trajectory(clip([6.0], spans=(-3.0, 3.0)), TrajectorySettings(**SKY, goal="median"))
    assert np.allclose(plan.median_after_px, 0.0, atol=1e-6)


def test_behind_goal_keeps_everything_behind_with_the_least_shift():
    plan = plan_trajectory(clip([0.0], spans=(-8.0, 6.0)), TrajectorySettings(**SKY, goal="behind", margin_pct=0.0))
    assert np.allclose(plan.hi_after_px, 0.0, atol=1e-6)


def test_disparity_scale_is_the_zoom_that_refills_the_width():
    assert disparity_scale(96.0, 960) == pytest.approx(10 / 9)  # 864 px left, zoomed back to 960
    assert disparity_scale(0.0, 960) == 1.0


def test_crop_mode_accounts_for_the_rescale():
    # p1 = 28 px, p99 = 50 px. Cropping c = Δ and zooming by 960 / (960 - Δ), the least Δ that brings p99 to the
    # 9.6 px front limit solves (50 - Δ) 960 / (960 - Δ) = 9.6: Δ = 38784 / 950.4 = 40.808 px (black edges: 40.4 px)
    plan = plan_trajectory(clip([40.0]), TrajectorySettings(**SKY, edge="crop", margin_pct=0.0))
    assert np.allclose(plan.shift_px, 38784 / 950.4, atol=1e-3)
    assert np.allclose(plan.crop_px, 38784 / 950.4, atol=1e-3)
    assert np.allclose(plan.hi_after_px, 9.6, atol=1e-3)
    assert np.allclose(plan.lo_after_px, -13.3767, atol=1e-3)  # (28 - 40.808) x 960 / 919.192
    black = plan_trajectory(clip([40.0]), TrajectorySettings(**SKY, edge="black", margin_pct=0.0))
    assert np.allclose(black.shift_px, 40.4, atol=1e-3) and np.allclose(black.crop_px, 0.0)


def test_unknown_goal_is_a_user_error():
    from comfortkit.errors import UserError

    with pytest.raises(UserError, match="goal"):
        TrajectorySettings(**SKY, goal="middle")
