"""Brightness and colour of the right eye relative to the left, over matched pixels (focus: focus.py).

The right view is warped onto the left with the disparity map (``x_R = x_L - d``); only pixels the
matcher marked valid, inside the right view and not clipped (8-bit levels 5..250 in both eyes)
count. A frame with fewer than MIN_PIXELS such pixels is not measured (NaN).

The sRGB EOTF, CIELAB and CIEDE2000 are colour_difference.py's (what colour-science computes, without its import).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from comfortkit.disparity import Disparity
from comfortkit.qc.colour_difference import delta_e_2000, linear_srgb_to_lab, srgb_eotf

MIN_PIXELS = 2000
COLOUR_SAMPLES = 2000
"""Luma and CIEDE2000 are taken on about this many matched pixels (evenly spaced), to bound their cost."""
BT709_LUMA = np.array([0.2126, 0.7152, 0.0722])
"""Relative luminance of linear BT.709/sRGB primaries (ITU-R BT.709-6 item 3.2)."""


@dataclass(frozen=True)
class ColourMatch:
    """``luma_ratio``: mean relative luminance (linear light) right / left; ``colour_delta_e2000``:
    median CIEDE2000 (CIE 142-2001) between matched pixels."""

    luma_ratio: float
    colour_delta_e2000: float
    reason: str = ""
    matched: np.ndarray | None = None
    """The pixels compared (bool, the views' size): focus.py compares them too."""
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
    """Luma ratio and median CIEDE2000 of the matched pixels (on an even sample of them)."""
    warped, valid = warped_right(right_rgb, disparity)
    # inRange's masks are uint8; its stubs type them as any numeric array, which & does not take
    unclipped = cv2.inRange(left_rgb, (5, 5, 5), (250, 250, 250)) & cv2.inRange(warped, (5, 5, 5), (250, 250, 250))  # type: ignore[operator]
    matched = cv2.erode(unclipped & valid.view(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    count = int(matched.sum())
    if count < MIN_PIXELS:
        nan = float("nan")
        return ColourMatch(nan, nan, f"too few matched pixels for colour ({count} < {MIN_PIXELS})")
    sample = np.flatnonzero(matched)[:: max(1, count // COLOUR_SAMPLES)]
    left_linear = srgb_eotf(left_rgb.reshape(-1, 3)[sample] / 255.0)
    right_linear = srgb_eotf(warped.reshape(-1, 3)[sample] / 255.0)
    luma_ratio = float((right_linear @ BT709_LUMA).mean() / max(1e-9, (left_linear @ BT709_LUMA).mean()))
    delta_e = float(np.median(delta_e_2000(linear_srgb_to_lab(left_linear), linear_srgb_to_lab(right_linear))))
    return ColourMatch(luma_ratio, delta_e, colour_fit=gain_offset_fit(left_linear, right_linear), matched=matched)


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
