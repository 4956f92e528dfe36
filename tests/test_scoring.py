"""Frame statistics and shot verdicts on hand-made disparity maps and frames."""

from __future__ import annotations

import numpy as np
import pytest

from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.shots import Shot, read_cut_list, shots_from_cuts
from comfortkit.comfort import budget_limits
from comfortkit.comfort.frame_stats import frame_stats
from comfortkit.comfort.histograms import BINS, Histograms, pooled_percentiles_pct
from comfortkit.comfort.scoring import score_shot
from comfortkit.disparity import Disparity
from comfortkit.display import DISPLAY_PRESETS
from comfortkit.io.timecode import Clock

TV = DISPLAY_PRESETS["tv-65"]
SKY = budget_limits("sky", TV)


def _stats(frame: int, disparity_pct: np.ndarray):
    """A 10-row frame whose columns hold these %W values, nearest at the centre and farthest at the
    edges (so no window violation unless asked for)."""
    ordered = np.sort(np.asarray(disparity_pct, dtype=np.float32))
    tent = np.concatenate([ordered[::2], ordered[1::2][::-1]])
    px = np.repeat((tent * tent.size / 100.0).reshape(1, -1), 10, axis=0)
    return frame_stats(frame, frame / 24.0, Disparity(px, np.ones(px.shape, dtype=bool)))


def _uniform(lo_pct: float, hi_pct: float, n: int = 1000) -> np.ndarray:
    return np.linspace(lo_pct, hi_pct, n)


def test_frame_percentiles_and_behind_share_on_a_known_ramp():
    values = _uniform(-2.0, 2.0, 1000)
    stats = _stats(0, values)
    assert stats.disp_p1_pct == pytest.approx(np.percentile(values, 1), abs=1e-4)
    assert stats.disp_p99_pct == pytest.approx(np.percentile(values, 99), abs=1e-4)
    # behind: d < -0.5 px = -0.05 %W at the 1000-px width.
    assert stats.behind_share == pytest.approx(np.mean(values < -0.05), abs=1e-3)


def test_invalid_pixels_are_left_out():
    px = np.array([[5.0, 5.0, -300.0, 5.0]] * 4, dtype=np.float32)
    valid = px > -100
    stats = frame_stats(0, 0.0, Disparity(px, valid))
    assert stats.valid_share == pytest.approx(0.75)
    assert stats.disp_p1_pct == pytest.approx(5.0 * 100 / 4)


def test_window_violation_is_content_in_front_at_the_edges():
    width = 500
    px = np.full((20, width), -3.0, dtype=np.float32)
    px[:, :4] = 6.0  # a left-edge band of 4 px in front; the band is 2 %W = 10 px
    stats = frame_stats(0, 0.0, Disparity(px, np.ones(px.shape, bool)))
    assert stats.window_left_share == pytest.approx(0.4)
    assert stats.window_right_share == 0.0


def test_pooled_percentiles_equal_percentiles_of_all_pixels():
    rng = np.random.default_rng(1)
    frames = [rng.normal(loc, 0.7, 4000) for loc in (-1.0, 0.0, 2.0)]
    histograms = Histograms.of([_stats(i, v) for i, v in enumerate(frames)])
    everything = np.concatenate(frames)
    np.testing.assert_allclose(
        pooled_percentiles_pct(histograms.summed(), (1, 50, 99)), np.percentile(everything, [1, 50, 99]), atol=0.02
    )
    assert histograms.summed().sum() == 10 * everything.size and list(histograms.totals()) == [40000] * 3  # 10 rows


def test_histograms_are_trimmed_to_their_occupied_bins():
    stats = _stats(0, _uniform(-1.0, 1.0))
    assert len(stats.histogram) <= 101 < BINS, "±1 %W spans 100 bins of 0.02 %W, not all 5000"
    assert stats.histogram[0] > 0 and stats.histogram[-1] > 0


def test_share_below_counts_the_divergent_tail():
    rows = [_stats(0, _uniform(-10.0, 0.0)), _stats(1, _uniform(2.0, 3.0)), _stats(2, _uniform(-20.0, -12.0))]
    histograms = Histograms.of(rows)
    np.testing.assert_allclose(histograms.share_below(-5.0), [0.5, 0.0, 1.0], atol=0.01)
    np.testing.assert_allclose(histograms[np.array([False, True, True])].share_below(-5.0), [0.0, 1.0], atol=0.01)


def _table(stats: list, shot: Shot) -> FrameTable:
    return FrameTable.build(stats, None, [shot], TV, Clock.of_file(24.0, None))


def _shot(frames_pct: list[np.ndarray], previous: list | None = None, limits=SKY):
    stats = [_stats(i * 12, values) for i, values in enumerate(frames_pct)]
    shot = Shot(2, 0, 12 * len(stats) - 1)
    return score_shot(shot, _table(stats, shot), _table(previous, shot) if previous else None, limits, TV, 24.0)


def test_inside_the_budget_is_ok():
    score = _shot([_uniform(-1.5, 0.8)] * 4)
    assert score.verdict == "ok" and score.reasons == ()
    assert score.disp_p99_pct == pytest.approx(np.percentile(_uniform(-1.5, 0.8), 99), abs=0.02)


def test_sustained_front_excess_fails_and_says_by_how_much():
    score = _shot([_uniform(-0.5, 1.6)] * 4)
    assert score.verdict == "fail"
    assert any("front" in r and "> 1.00 %W" in r for r in score.reasons)


def test_a_brief_excursion_within_sky_brief_limit_warns():
    frames = [_uniform(-1.0, 0.5)] * 7 + [_uniform(-0.5, 2.2)]
    score = _shot(frames)
    assert score.verdict == "warn"
    assert any("brief excursion" in r for r in score.reasons)
    assert score.worst_frame == 7 * 12


def test_a_brief_excursion_beyond_the_brief_limit_fails():
    frames = [_uniform(-1.0, 0.5)] * 7 + [_uniform(-0.5, 2.9)]
    assert _shot(frames).verdict == "fail"


def test_total_range_over_three_pct_fails_even_when_each_side_is_inside():
    assert _shot([_uniform(-1.99, 0.99)] * 3).verdict == "ok"
    wide = _shot([np.concatenate([np.full(50, -1.95), _uniform(-1.9, 0.9, 900), np.full(50, 1.3)])] * 4)
    assert any("total range" in r for r in wide.reasons) and wide.verdict == "fail"


def test_divergence_fails_on_any_budget():
    divergence_only = budget_limits("divergence", TV)
    score = _shot([_uniform(-6.0, 0.0)] * 3, limits=divergence_only)
    assert score.verdict == "fail" and any("divergence" in r for r in score.reasons)
    assert score.divergent_share > 0.2


def test_a_depth_jump_at_the_cut_warns():
    previous = [_stats(0, _uniform(-2.0, -1.0))]
    score = _shot([_uniform(0.0, 0.9)] * 3, previous=previous)
    assert score.jump_pct == pytest.approx(1.95, abs=0.05)
    small = _shot([_uniform(0.0, 0.9)] * 3, previous=[_stats(0, _uniform(-0.5, 0.5))])
    assert score.verdict == "ok" and small.verdict == "ok"  # under the default 2 %W limit
    big = _shot([_uniform(0.0, 0.9)] * 3, previous=[_stats(0, _uniform(-3.0, -2.0))])
    assert big.verdict == "warn" and any("depth jump" in r for r in big.reasons)


def test_shots_from_cuts_cover_every_frame():
    shots = shots_from_cuts([30, 0, 60, 60, 200], 90)
    assert [(s.shot, s.start_frame, s.end_frame) for s in shots] == [(1, 0, 29), (2, 30, 59), (3, 60, 89)]


def test_cut_list_file(tmp_path):
    path = tmp_path / "cuts.txt"
    path.write_text("# cuts\n48\n\n96\n")
    assert read_cut_list(path) == [48, 96]
    path.write_text("48\nforty\n")
    from comfortkit.errors import UserError

    with pytest.raises(UserError, match="line 2|Line 2"):
        read_cut_list(path)
