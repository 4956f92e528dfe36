"""2D sold as 3D: frames whose eyes are identical, or whose one eye is frozen or black.

Judged on every decoded frame from ``motion.py``'s signals (8-bit luma, 5x5-blurred small views):

- identical: the eyes differ by less than IDENTICAL_LEVELS on average (grain and coding noise
  leave about 1 level; real disparity usually leaves several at the outlines), and the matcher
  found no depth there: a smooth picture with little texture (sky, water) can differ by less than
  a level between real 3-D eyes, but its disparity is not zero. A frame counts as having depth
  when the last analysed frame up to it (or the first, before any) had p1 or p99 beyond
  DEPTH_PCT;
- frozen: FROZEN_MIN_FRAMES frames in a row where one eye changed by less than FROZEN_SHARE of
  what the other changed since the previous frame, while the other changed by more than
  MOVING_LEVELS (a still shot is not frozen), or one eye's picture did not move (under
  FROZEN_MOTION_PX) while the other's moved by more than MOVING_PX (a slow camera move changes
  each frame by less than a level, but it moves the picture);
- black: one eye's brightest level is below BLACK_LEVEL while the other's is above 2x it.
"""

from __future__ import annotations

import numpy as np

IDENTICAL_LEVELS = 1.0
FROZEN_SHARE = 0.1
MOVING_LEVELS = 1.5
FROZEN_MOTION_PX, MOVING_PX = 0.03, 0.2
"""px a frame at the eye size: an eye view that repeats measures 0 ± 0.01 px of motion (motion.py), a camera that
moves at all some tenths of a pixel."""
FROZEN_MIN_FRAMES = 3
"""A still picture in one eye only counts as frozen for this many frames in a row: a camera that turns back stands
still for a frame, while a late eye still moves."""
DEPTH_PCT = 0.3
"""|disparity| (%W) of the p1 or p99 past which a frame's eyes are not identical (identical eyes match at 0 but
for sub-pixel noise)."""
BLACK_LEVEL = 32.0
"""Brightest level of an eye counted as black (video black is 16 in limited range)."""


def not_3d_frames(signals: dict[str, np.ndarray], depth: tuple[np.ndarray, np.ndarray] | None = None) -> dict:
    """Per fed frame, boolean arrays ``identical``, ``frozen``, ``black`` and their union ``not_3d``, and ``still``:
    the frames where one eye stood still while the other moved, frozen or not (they carry no timing); ``depth``:
    (analysed frame indices, their largest |p1|, |p99| in %W), ascending."""
    with np.errstate(invalid="ignore"):
        identical = signals["eye_difference"] < IDENTICAL_LEVELS
        if depth is not None and len(depth[0]):
            analysed, extent_pct = depth
            last = np.clip(np.searchsorted(analysed, signals["frames"], side="right") - 1, 0, len(analysed) - 1)
            identical &= ~(extent_pct[last] > DEPTH_PCT)
        left, right = signals["change_left"], signals["change_right"]
        moved = {side: np.hypot(signals[f"dx_{side}_px"], signals[f"dy_{side}_px"]) for side in ("left", "right")}
        still = (
            ((right < FROZEN_SHARE * left) & (left > MOVING_LEVELS))
            | ((left < FROZEN_SHARE * right) & (right > MOVING_LEVELS))
            | ((moved["right"] < FROZEN_MOTION_PX) & (moved["left"] > MOVING_PX))
            | ((moved["left"] < FROZEN_MOTION_PX) & (moved["right"] > MOVING_PX))
        )
        frozen = _runs_of(still, FROZEN_MIN_FRAMES)
        peak_left, peak_right = signals["peak_left"], signals["peak_right"]
        black = ((peak_right < BLACK_LEVEL) & (peak_left > 2 * BLACK_LEVEL)) | (
            (peak_left < BLACK_LEVEL) & (peak_right > 2 * BLACK_LEVEL)
        )
    return {
        "identical": identical,
        "still": still,
        "frozen": frozen,
        "black": black,
        "not_3d": identical | frozen | black,
    }


def _runs_of(flags: np.ndarray, length: int) -> np.ndarray:
    """``flags`` kept only in runs of at least ``length`` consecutive True."""
    padded = np.concatenate([[0], flags.astype(np.int8), [0]])
    edges = np.flatnonzero(np.diff(padded))
    kept = np.zeros(len(flags), bool)
    for start, end in zip(edges[0::2], edges[1::2]):
        if end - start >= length:
            kept[start:end] = True
    return kept
