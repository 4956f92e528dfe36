"""How many frames the right eye lags the left, from each eye's vertical motion over a shot.

A late eye under a horizontal pan looks like a ZDP shift (STEREO.md §8), but vertical motion is
free of disparity: if the right eye is k frames late, its vertical motion is the left's, k frames
later (dy_R(t) = dy_L(t - k)). We take the normalised cross-correlation of the two per-frame
vertical-motion series for whole lags |k| <= MAX_LAG_FRAMES, its peak, and refine it to a
sub-frame lag with a parabola through the peak and its neighbours. + = right eye late.
"""

from __future__ import annotations

import numpy as np

MAX_LAG_FRAMES = 4
MIN_FRAMES = 24
MIN_MOTION_PX = 0.3
"""Standard deviation of the per-frame vertical motion (px at height H) below which there is no evidence."""
MIN_CORRELATION = 0.6


def eye_delay_frames(dy_left_px: np.ndarray, dy_right_px: np.ndarray) -> tuple[float, str]:
    """(delay in frames, + = right late; reason if not measured) from consecutive frames' vertical motion."""
    nan = float("nan")
    usable = np.isfinite(dy_left_px) & np.isfinite(dy_right_px)
    if usable.sum() < MIN_FRAMES:
        return nan, f"too few consecutive frames for the eye delay ({int(usable.sum())} < {MIN_FRAMES})"
    motion = float(np.nanstd(dy_left_px[usable]))
    if motion < MIN_MOTION_PX:
        return nan, f"too little vertical motion for the eye delay ({motion:.2f} px/frame < {MIN_MOTION_PX} px/frame)"
    lags = np.arange(-MAX_LAG_FRAMES, MAX_LAG_FRAMES + 1)
    scores = np.array([_correlation(dy_left_px, dy_right_px, k) for k in lags])
    if not np.isfinite(scores).any() or np.nanmax(scores) < MIN_CORRELATION:
        return (
            nan,
            f"the eyes' vertical motions do not agree at any delay "
            f"(best correlation {np.nanmax(scores):.2f} < {MIN_CORRELATION})",
        )
    i = int(np.nanargmax(scores))
    offset = 0.0
    if 0 < i < len(lags) - 1 and np.isfinite(scores[i - 1]) and np.isfinite(scores[i + 1]):
        a, b, c = scores[i - 1], scores[i], scores[i + 1]
        if a - 2 * b + c < 0:
            offset = 0.5 * (a - c) / (a - 2 * b + c)
    return float(lags[i] + offset), ""


def _correlation(left: np.ndarray, right: np.ndarray, lag: int) -> float:
    """corr(right[t], left[t - lag]) over the frames where both are known."""
    if lag >= 0:
        a, b = right[lag:], left[: len(left) - lag]
    else:
        a, b = right[:lag], left[-lag:]
    both = np.isfinite(a) & np.isfinite(b)
    if both.sum() < MIN_FRAMES // 2:
        return float("nan")
    a, b = a[both] - a[both].mean(), b[both] - b[both].mean()
    return float(np.dot(a, b) / max(1e-12, np.sqrt(np.dot(a, a) * np.dot(b, b))))
