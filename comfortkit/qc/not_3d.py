"""2D sold as 3D: frames whose eyes are identical, or whose one eye is frozen or black.

Judged on every decoded frame from ``motion.py``'s signals (8-bit luma, 5x5-blurred small views):

- identical: the eyes differ by less than IDENTICAL_LEVELS on average (grain and coding noise
  leave about 1 level; any real disparity leaves several at the outlines);
- frozen: one eye changed by less than FROZEN_SHARE of what the other changed since the previous
  frame, while the other changed by more than MOVING_LEVELS (a still shot is not frozen);
- black: one eye's brightest level is below BLACK_LEVEL while the other's is above 2x it.
"""

from __future__ import annotations

import numpy as np

IDENTICAL_LEVELS = 1.0
FROZEN_SHARE = 0.1
MOVING_LEVELS = 1.5
BLACK_LEVEL = 32.0
"""Brightest level of an eye counted as black (video black is 16 in limited range)."""


def not_3d_frames(signals: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per fed frame, boolean arrays ``identical``, ``frozen``, ``black`` and their union ``not_3d``."""
    with np.errstate(invalid="ignore"):
        identical = signals["eye_difference"] < IDENTICAL_LEVELS
        left, right = signals["change_left"], signals["change_right"]
        frozen = ((right < FROZEN_SHARE * left) & (left > MOVING_LEVELS)) | (
            (left < FROZEN_SHARE * right) & (right > MOVING_LEVELS)
        )
        peak_left, peak_right = signals["peak_left"], signals["peak_right"]
        black = ((peak_right < BLACK_LEVEL) & (peak_left > 2 * BLACK_LEVEL)) | (
            (peak_left < BLACK_LEVEL) & (peak_right > 2 * BLACK_LEVEL)
        )
    return {"identical": identical, "frozen": frozen, "black": black, "not_3d": identical | frozen | black}
