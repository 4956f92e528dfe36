"""Brightness, colour and focus of the right eye relative to the left, over matched pixels.

The right view is warped onto the left with the disparity map (``x_R = x_L - d``); only pixels the
matcher marked valid, inside the right view and not clipped (8-bit levels 5..250 in both eyes)
count. A frame with fewer than MIN_PIXELS such pixels is not measured (NaN).

Colour science (the sRGB EOTF, CIELAB, CIEDE2000) comes from colour-science; its import (about 1 s,
once per process) happens on the matcher's thread at the first analysed frame, while decoding goes on.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from comfortkit.disparity import Disparity

MIN_PIXELS = 2000
MIN_DETAIL_LEVELS = 3.0
"""Least standard deviation (8-bit levels) of the Laplacian of the left view, blurred by sigma 1 px against grain, on
the matched pixels, for a focus comparison: textured scenes at the 640 px matching width measure 4.7-9 (the shipped
and Middlebury 2005 pairs, motorcycle), smooth sky, water and plaster 0.7-2.1 (qc/validation.py's scenes)."""
COLOUR_SAMPLES = 2000
"""Luma and CIEDE2000 are taken on about this many matched pixels (evenly spaced), to bound their cost."""
BT709_LUMA = np.array([0.2126, 0.7152, 0.0722])
"""Relative luminance of linear BT.709/sRGB primaries (ITU-R BT.709-6 item 3.2)."""


@dataclass(frozen=True)
class ColourMatch:
    """``luma_ratio``: mean relative luminance (linear light) right / left; ``colour_delta_e2000``:
    median CIEDE2000 (CIE 142-2001) between matched pixels; ``sharpness_ratio``: contrast-normalised
    variance of the Laplacian right / left on the matched pixels (< 1: right softer)."""

    luma_ratio: float
    colour_delta_e2000: float
    sharpness_ratio: float
    reason: str = ""
    colour_fit: tuple[float, ...] = ()
    """Orthogonal-regression fit, per channel in linear light, of the left eye from the right on the matched
    pixels: ``left = gain * right + offset``; (gain R, G, B, offset R, G, B), empty when not measured.
    What ``correct.colour`` applies to the right eye."""


def warped_right(
    right_rgb: np.ndarray, disparity: Disparity, interpolation: int = cv2.INTER_LINEAR
) -> tuple[np.ndarray, np.ndarray]:
    """The right view resampled onto the left's pixels, and where that is valid (matched, inside the view)."""
    height, width = disparity.px.shape
    map_x = (np.arange(width, dtype=np.float32)[None, :] - np.nan_to_num(disparity.px)).astype(np.float32)
    map_y = np.broadcast_to(np.arange(height, dtype=np.float32)[:, None], (height, width))
    warped = cv2.remap(right_rgb, map_x, np.ascontiguousarray(map_y), interpolation, borderMode=cv2.BORDER_REPLICATE)
    return warped, disparity.valid & (map_x >= 0) & (map_x <= width - 1)


def measure_colour(left_rgb: np.ndarray, right_rgb: np.ndarray, disparity: Disparity) -> ColourMatch:
    """Luma ratio, median CIEDE2000 and sharpness ratio of the matched pixels (colour on an even sample of them)."""
    import colour

    warped, valid = warped_right(right_rgb, disparity)
    unclipped = cv2.inRange(left_rgb, (5, 5, 5), (250, 250, 250)) & cv2.inRange(warped, (5, 5, 5), (250, 250, 250))
    matched = cv2.erode(unclipped & valid.view(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    count = int(matched.sum())
    if count < MIN_PIXELS:
        nan = float("nan")
        return ColourMatch(nan, nan, nan, f"too few matched pixels for colour ({count} < {MIN_PIXELS})")
    sample = np.flatnonzero(matched)[:: max(1, count // COLOUR_SAMPLES)]
    left_linear = colour.models.eotf_sRGB(left_rgb.reshape(-1, 3)[sample] / 255.0)
    right_linear = colour.models.eotf_sRGB(warped.reshape(-1, 3)[sample] / 255.0)
    luma_ratio = float((right_linear @ BT709_LUMA).mean() / max(1e-9, (left_linear @ BT709_LUMA).mean()))
    lab = [
        colour.XYZ_to_Lab(colour.RGB_to_XYZ(v, "sRGB", apply_cctf_decoding=False)) for v in (left_linear, right_linear)
    ]
    delta_e = float(np.median(colour.delta_E(lab[0], lab[1], method="CIE 2000")))
    sharpness = sharpness_ratio(left_rgb, right_rgb, disparity, matched)
    return ColourMatch(
        luma_ratio,
        delta_e,
        sharpness,
        "" if np.isfinite(sharpness) else f"too little fine detail to judge focus (< {MIN_DETAIL_LEVELS} levels)",
        colour_fit=gain_offset_fit(left_linear, right_linear),
    )


def gain_offset_fit(left_linear: np.ndarray, right_linear: np.ndarray) -> tuple[float, ...]:
    """(gain R, G, B, offset R, G, B) of ``left = gain * right + offset`` per channel (values 0..1).

    Orthogonal (total least squares) regression: both eyes carry grain and warp errors, which
    would bias an ordinary least-squares gain towards 0 (regression dilution).
    """
    gains, offsets = [], []
    for channel in range(3):
        x, y = right_linear[:, channel], left_linear[:, channel]
        covariance = np.cov(x, y)
        eigenvalues, eigenvectors = np.linalg.eigh(covariance)
        direction = eigenvectors[:, int(np.argmax(eigenvalues))]
        gain = float(direction[1] / direction[0]) if abs(direction[0]) > 1e-12 else float("nan")
        gains.append(gain)
        offsets.append(float(y.mean() - gain * x.mean()))
    return tuple(gains + offsets)


def sharpness_ratio(left_rgb: np.ndarray, right_rgb: np.ndarray, disparity: Disparity, matched: np.ndarray) -> float:
    """Variance of the Laplacian (Pech-Pacheco et al. 2000) of the right eye / the left, on ``matched``, each
    relative to its eye's picture variance there (a brightness or contrast mismatch, which ``luma_ratio``
    reports, would otherwise read as focus: a 0.8 linear gain alone gave 0.74-0.78, contrast-normalised 0.89-0.94).

    Each view's Laplacian is taken on the view itself; the right one is then looked up at the
    matching pixels (nearest), so neither interpolation nor warp seams change it. NaN where the left
    view has too little fine detail for focus to show (MIN_DETAIL_LEVELS): a smooth sky or wall reads
    about 1 whatever the focus, since only grain is left to sharpen or soften.
    """
    inner = cv2.erode(matched.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    if inner.sum() < MIN_PIXELS:
        return float("nan")
    greys = [cv2.cvtColor(v, cv2.COLOR_RGB2GRAY).astype(np.float32) for v in (left_rgb, right_rgb)]
    if float(cv2.Laplacian(cv2.GaussianBlur(greys[0], (0, 0), 1.0), cv2.CV_32F)[inner].std()) < MIN_DETAIL_LEVELS:
        return float("nan")
    left, right = (cv2.merge([grey, cv2.Laplacian(grey, cv2.CV_32F)]) for grey in greys)
    right, _ = warped_right(right, disparity, cv2.INTER_NEAREST)
    picture, focus = (float(right[..., c][inner].var() / max(1e-9, left[..., c][inner].var())) for c in (0, 1))
    return focus / max(1e-9, picture)
