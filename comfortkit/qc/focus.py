"""Focus of the right eye relative to the left: the contrast-normalised variance of the Laplacian over matched pixels,
and when it cannot be judged."""

from __future__ import annotations

import cv2
import numpy as np

from comfortkit.disparity import Disparity
from comfortkit.qc.colour import MIN_PIXELS, warped_right

MIN_DETAIL_LEVELS = 3.0
"""Least standard deviation (8-bit levels) of the Laplacian of the left view, blurred by sigma 1 px against grain, for
a focus comparison: textured scenes at the 640 px matching width measure 4.7-9 (the shipped and Middlebury 2005
pairs, motorcycle), smooth sky, water and plaster 0.7-2.1 (groundtruth/qc_matrix.py's scenes)."""
MAX_VERTICAL_PX = 6.0
"""Vertical offset (px at 1080 lines, scaled to H; the vertical limit is 7.6) past which focus is not compared: the
matcher's disparity, which pairs the pixels compared, is unreliable with the eyes this far apart, and mismatched
pixels read as a focus difference (shots of the QC validation matrix 15 px apart read 1.3-1.6)."""


def sharpness_ratio(
    left_rgb: np.ndarray, right_rgb: np.ndarray, disparity: Disparity, matched: np.ndarray, vertical_px: float,
    eye_height_px: int,
) -> tuple[float, str]:  # fmt: skip
    """(right / left variance of the Laplacian (Pech-Pacheco et al. 2000) on ``matched``, each relative to its eye's
    picture variance there, < 1: right softer; reason if not measured), on the colour measures' views and pixels.

    The normalisation keeps a brightness or contrast mismatch, which ``luma_ratio`` reports, from reading as focus (a
    0.8 linear gain alone gave 0.74-0.78, normalised 0.89-0.94). Each view's Laplacian is taken on the view itself;
    the right one is then looked up at the matching pixels (nearest), so neither interpolation nor warp seams change
    it. NaN where the left view has too little fine detail for focus to show (a smooth sky or wall reads about 1
    whatever the focus: only grain is left to sharpen or soften), where the eyes are vertically apart by more than
    MAX_VERTICAL_PX (``vertical_px``: the measured offset, px at ``eye_height_px``) or where that offset is not
    known (no geometry fit).
    """
    nan = float("nan")
    if not np.isfinite(vertical_px):
        return nan, "the eyes' vertical alignment is not known: focus not compared"
    if abs(vertical_px) > MAX_VERTICAL_PX * eye_height_px / 1080:
        return nan, "eyes vertically apart: focus not compared"
    inner = cv2.erode(matched.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    if inner.sum() < MIN_PIXELS:
        return nan, f"too few matched pixels to judge focus ({int(inner.sum())} < {MIN_PIXELS})"
    greys = [cv2.cvtColor(v, cv2.COLOR_RGB2GRAY).astype(np.float32) for v in (left_rgb, right_rgb)]
    if float(cv2.Laplacian(cv2.GaussianBlur(greys[0], (0, 0), 1.0), cv2.CV_32F)[inner].std()) < MIN_DETAIL_LEVELS:
        return nan, f"too little fine detail to judge focus (< {MIN_DETAIL_LEVELS} levels)"
    left, right = (cv2.merge([grey, cv2.Laplacian(grey, cv2.CV_32F)]) for grey in greys)
    right, _ = warped_right(right, disparity, cv2.INTER_NEAREST)
    picture, focus = (float(right[..., c][inner].var() / max(1e-9, left[..., c][inner].var())) for c in (0, 1))
    return focus / max(1e-9, picture), ""
