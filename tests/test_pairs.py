"""Ground-truth loaders, masks, manifests and the signed ZDP relabelling of comfortkit.io.pairs."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from comfortkit.errors import UserError
from comfortkit.io.pairs import (
    load_manifest,
    load_pair,
    load_shared_pair,
    load_shared_pairs,
    motorcycle,
    read_disparity,
    resize_pair,
    shift_zdp,
    visible_mask,
)

SHIPPED = Path(__file__).resolve().parents[1] / "comfortkit" / "data" / "pairs"


def test_middlebury_ground_truth_ranges_match_their_notes():
    tsukuba = load_shared_pair(SHIPPED / "tsukuba").disparity_px
    venus = load_shared_pair(SHIPPED / "venus").disparity_px
    assert (np.nanmin(tsukuba), np.nanmax(tsukuba)) == (5.0, 14.0)
    assert np.isnan(tsukuba).mean() > 0.05  # the 0-valued border is unknown
    assert (venus.min(), venus.max()) == (3.0, 19.75) and not np.isnan(venus).any()


def test_motorcycle_unknown_pixels_become_nan():
    pair = motorcycle()
    assert pair.left.shape == (500, 741, 3)
    assert 0.06 < np.isnan(pair.disparity_px).mean() < 0.09  # 7.3 % inf in scikit-image's copy


def _write_pfm(path: Path, image: np.ndarray) -> None:
    with open(path, "wb") as f:
        f.write(b"Pf\n%d %d\n-1.0\n" % (image.shape[1], image.shape[0]))
        f.write(np.ascontiguousarray(image[::-1], dtype="<f4").tobytes())  # PFM rows run bottom-up


def test_pfm_round_trip_keeps_values_orientation_and_unknowns(tmp_path):
    truth = np.arange(12, dtype=np.float32).reshape(3, 4) - 5.5
    truth[0, 1] = np.inf
    _write_pfm(tmp_path / "d.pfm", truth)
    read = read_disparity(tmp_path / "d.pfm")
    assert np.isnan(read[0, 1])
    known = np.isfinite(truth)
    np.testing.assert_array_equal(read[known], truth[known])


def test_kitti_16_bit_png_is_value_over_256_with_zero_unknown(tmp_path):
    stored = np.array([[0, 256, 65535], [128, 25600, 1]], dtype=np.uint16)
    cv2.imwrite(str(tmp_path / "kitti.png"), stored)
    read = read_disparity(tmp_path / "kitti.png", scale=256)
    assert np.isnan(read[0, 0])
    np.testing.assert_allclose(read[[0, 0, 1, 1, 1], [1, 2, 0, 1, 2]], [1.0, 65535 / 256, 0.5, 100.0, 1 / 256])


def test_integer_ground_truth_without_scale_is_a_user_error(tmp_path):
    cv2.imwrite(str(tmp_path / "d.png"), np.full((2, 2), 40, np.uint8))
    with pytest.raises(UserError, match="scale"):
        read_disparity(tmp_path / "d.png")


def test_shift_relabels_d_minus_delta_and_warping_confirms_it():
    pair = resize_pair(load_shared_pair(SHIPPED / "venus"), 320)
    height, width = pair.disparity_px.shape
    x = np.arange(width, dtype=np.float32)[None, :]
    rows = np.broadcast_to(np.arange(height, dtype=np.float32)[:, None], (height, width))

    inside = (x - pair.disparity_px > 14) & (x - pair.disparity_px < width - 15)  # clear of the shifted-in edges

    def warp_error(view, disparity):
        """Mean |left - right sampled at x - d| (8-bit levels) over ``inside``."""
        sampled = cv2.remap(view, x - disparity, rows, cv2.INTER_LINEAR)
        return np.abs(sampled.astype(float) - pair.left.astype(float))[inside].mean()

    baseline = warp_error(pair.right, pair.disparity_px)
    for delta in (-12, 10):
        shifted = shift_zdp(pair, delta)
        np.testing.assert_array_equal(shifted.disparity_px, pair.disparity_px - delta)
        assert warp_error(shifted.right, shifted.disparity_px) == pytest.approx(baseline, rel=0.05)
        assert warp_error(shifted.right, pair.disparity_px + delta) > 2 * baseline  # the opposite sign is wrong


def test_resize_scales_disparity_with_width():
    pair = load_shared_pair(SHIPPED / "venus")
    doubled = resize_pair(pair, 868)
    assert doubled.left.shape[:2] == (766, 868)
    assert np.nanmax(doubled.disparity_px) == pytest.approx(2 * 19.75)


def test_visible_mask_marks_frame_exits_and_pixels_hidden_behind_a_nearer_surface():
    disparity = np.full((1, 10), 2.0, np.float32)
    disparity[0, 6:8] = 4.0  # a near object: its right-view columns 2..3 hide background pixels 4..5
    visible = visible_mask(disparity)[0]
    np.testing.assert_array_equal(visible, [False, False, True, True, False, False, True, True, True, True])


def test_manifest_and_shared_folder_load_the_same_pair(tmp_path):
    venus = SHIPPED / "venus"
    cv2.imwrite(str(tmp_path / "mask.png"), np.full((383, 434), 255, np.uint8))
    (tmp_path / "pairs.csv").write_text(
        "name,left,right,disparity,scale,mask\n"
        f"v,{venus / 'left.png'},{venus / 'right.png'},{venus / 'disp_left_x8.pgm'},8,mask.png\n"
    )
    from_manifest = load_manifest(tmp_path / "pairs.csv")[0]
    from_folder = {p.name: p for p in load_shared_pairs(SHIPPED)}["venus"]
    assert from_manifest.name == "v" and from_manifest.nonoccluded.all()
    np.testing.assert_array_equal(from_manifest.disparity_px, from_folder.disparity_px)


def test_mask_of_another_size_is_a_user_error(tmp_path):
    venus = SHIPPED / "venus"
    cv2.imwrite(str(tmp_path / "mask.png"), np.full((10, 10), 255, np.uint8))
    with pytest.raises(UserError, match="10x10"):
        load_pair(venus / "left.png", venus / "right.png", venus / "disp_left_x8.pgm", 8, mask=tmp_path / "mask.png")


def test_manifest_with_a_non_numeric_scale_is_a_user_error(tmp_path):
    venus = SHIPPED / "venus"
    (tmp_path / "pairs.csv").write_text(
        f"name,left,right,disparity,scale\nv,{venus / 'left.png'},{venus / 'right.png'},"
        f"{venus / 'disp_left_x8.pgm'},eight\n"
    )
    with pytest.raises(UserError, match="line 2"):
        load_manifest(tmp_path / "pairs.csv")
