"""HIT exactness: shifting a pair by Δ gives measured d_new = d_old - Δ (scaled by N/(N-c) when cropping)."""

import cv2
import numpy as np
import pytest

from comfortkit.disparity import SearchRange
from comfortkit.groundtruth.synth import _fit_canvas, render_right_view, shipped_pair
from comfortkit.matchers import create
from comfortkit.render.hit import floating_window_px, shift_views
from comfortkit.render.rerender import wide_views

N, H = 480, 270


def textured_pair(disparity_px: float, width: int = N, height: int = H, seed: int = 1):
    """A band-limited random texture and the same texture moved left by ``disparity_px`` (d = x_L - x_R)."""
    rng = np.random.default_rng(seed)
    base = cv2.GaussianBlur(rng.uniform(0, 255, (height, width + 64, 3)).astype(np.float32), (0, 0), 2.0)

    def move(x):
        return cv2.warpAffine(
            base,
            np.float32([[1, 0, x], [0, 1, 0]]),
            (width + 64, height),
            flags=cv2.INTER_CUBIC,
            borderMode=cv2.BORDER_REFLECT,
        )[:, 32 : 32 + width]

    return np.clip(move(0.0), 0, 255).astype(np.uint8), np.clip(move(-disparity_px), 0, 255).astype(np.uint8)


def measured_shift_px(left, right, margin: int = 40) -> float:
    """Global d = x_L - x_R of two views: phase correlation (Hann window) refined on the re-aligned pair."""
    gray = lambda v: cv2.cvtColor(v, cv2.COLOR_RGB2GRAY).astype(np.float64)  # noqa: E731
    core = lambda v: v[20:-20, margin:-margin]  # noqa: E731
    left, right = gray(left), gray(right)
    window = cv2.createHanningWindow(core(left).shape[::-1], cv2.CV_64F)
    estimate = 0.0
    for _ in range(3):
        aligned = cv2.warpAffine(
            right, np.float64([[1, 0, estimate], [0, 1, 0]]), right.shape[::-1], flags=cv2.INTER_CUBIC
        )
        (dx, _), _ = cv2.phaseCorrelate(core(aligned), core(left), window)
        estimate += dx
    return estimate


@pytest.mark.parametrize("shift", [-7.3, 0.0, 4.5, 12.25])
def test_shift_is_exact_at_full_width(shift):
    left, right = textured_pair(3.0)
    assert measured_shift_px(left, right) == pytest.approx(3.0, abs=0.03)
    new_left, new_right = shift_views(left, right, shift, N, H)
    assert measured_shift_px(new_left, new_right) == pytest.approx(3.0 - shift, abs=0.06)


def test_shift_on_squeezed_views_is_in_px_of_the_unsqueezed_width():
    # half-SBS: views stored N/2 wide; a shift of 10 px at N is 5 px in the stored view
    left, right = textured_pair(4.0, width=N // 2)
    new_left, new_right = shift_views(left, right, 10.0, N, H)
    assert new_left.shape == left.shape
    assert 2.0 * measured_shift_px(new_left, new_right, margin=20) == pytest.approx(8.0 - 10.0, abs=0.1)
    # the same views written unsqueezed (e.g. for the anaglyph) keep the disparity in px at N
    wide_left, wide_right = shift_views(left, right, 10.0, N, H, output_size=(N, H))
    assert wide_left.shape == (H, N, 3)
    assert measured_shift_px(wide_left, wide_right) == pytest.approx(8.0 - 10.0, abs=0.1)


def test_black_edges_are_the_empty_half_shift_bands():
    left, right = textured_pair(0.0)
    new_left, new_right = shift_views(left, right, 20.0, N, H)
    assert new_left[:, -9:].max() == 0 and new_left[:, :-11].min(axis=1).mean() > 0  # left moved left by 10
    assert new_right[:, :9].max() == 0 and new_right[:, 11:].min(axis=1).mean() > 0


def test_half_top_bottom_anaglyph_views_reuse_the_packed_shift():
    # a half-TAB view is squeezed vertically only: shifting it, then unsqueezing, is the shift at N x H
    left, right = textured_pair(3.0, height=H // 2)
    settings = dict(shift_px=7.3, eye_width_px=N, eye_height_px=H, crop_px=0.0, window_left_px=8.0, window_right_px=0.0)
    packed = shift_views(left, right, output_size=(N, H // 2), **settings)
    reused = wide_views(left, right, packed, (N, H // 2), settings)
    direct = shift_views(left, right, output_size=(N, H), **settings)
    for ours, theirs in zip(reused, direct):
        difference = np.abs(ours.astype(int) - theirs.astype(int))
        assert (
            ours.shape == (H, N, 3) and difference.max() <= 2 and difference.mean() < 0.5
        )  # uint8 rounding in between
    assert reused[0][:, :8].max() == 0 and measured_shift_px(*reused) == pytest.approx(
        measured_shift_px(*direct), abs=0.05
    )


def test_crop_and_rescale_scales_disparity_and_fills_the_frame():
    left, right = textured_pair(2.0)
    shift, crop = 10.0, 10.0
    new_left, new_right = shift_views(left, right, shift, N, H, crop_px=crop)
    assert new_left[:, :2].min() > 0 and new_left[:, -2:].min() > 0  # no black band: zoomed past it
    scale = N / (N - crop)
    assert measured_shift_px(new_left, new_right) == pytest.approx(scale * (2.0 - shift), abs=0.05)


def test_floating_window_masks_the_violating_edges():
    left, right = textured_pair(0.0)
    new_left, new_right = shift_views(left, right, 0.0, N, H, window_left_px=12.0, window_right_px=6.0)
    assert new_left[:, :12].max() == 0 and new_left[:, 12:].min(axis=1).mean() > 0
    assert new_right[:, -6:].max() == 0 and new_right[:, :-6].min(axis=1).mean() > 0
    widths = floating_window_px(np.array([1, 1, 2, 2]), np.array([3.0, 5.0, -2.0, 4.0]), np.array([0.2, 0.0, 0.5, 0.0]))
    assert widths == {1: 3.0, 2: 0.0}


def test_shift_of_a_real_pair_with_ground_truth_moves_every_disparity_by_delta():
    left, truth = _fit_canvas(shipped_pair("tsukuba"), N, H)
    right = render_right_view(left, truth)
    matcher = create("sgbm")
    search = SearchRange(-40.0, 40.0)
    core = np.zeros(truth.shape, bool)
    core[10:-10, 40:-40] = True  # away from the black bands
    before = matcher.match(left, right, search)
    for shift in (9.5, -6.25):
        after = matcher.match(*shift_views(left, right, shift, N, H), search)
        # SGBM's sub-pixel estimate locks to its 1/16 px grid by up to ~0.25 px: hence the tolerance
        change = np.median(after.px[after.valid & core]) - np.median(before.px[before.valid & core])
        assert change == pytest.approx(-shift, abs=0.3)
        assert np.median(after.px[after.valid & core]) == pytest.approx(np.median(truth[core]) - shift, abs=0.5)
