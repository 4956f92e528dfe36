"""Per-frame application of the shots' eye corrections (comfortkit/corrections.py) in the render loop.

Per decoded frame, in this order: eyes swapped back, the early eye delayed by whole frames (a
short history of the shot's stored views; the shot's first frame is repeated until the history is
long enough), the right eye colour-matched; the geometry goes to render/hit.py's warp as a matrix.
"""

from __future__ import annotations

from bisect import bisect_right
from collections import deque
from typing import TYPE_CHECKING

import numpy as np

from comfortkit.render.align import correction_matrix
from comfortkit.render.colour_match import apply_lut, colour_lut

if TYPE_CHECKING:
    from comfortkit.corrections import ShotCorrection


class EyeCorrections:
    """The corrections of every shot, fed the stored views frame by frame in decode order."""

    def __init__(self, corrections: list[ShotCorrection], eye_width_px: int, eye_height_px: int):
        self.corrections = corrections
        self.starts = [c.start_frame for c in corrections]
        self.luts = {c.shot: colour_lut(c.colour_gain, c.colour_offset) for c in corrections if c.grades}
        self.matrices = {
            c.shot: correction_matrix(
                c.vertical_px, c.roll_deg, c.scale_pct, eye_width_px, eye_height_px, inverse=c.swapped
            )
            for c in corrections
            if c.warps
        }
        self.history: deque = deque()
        self.current: int | None = None

    def shot_of(self, index: int) -> ShotCorrection:
        return self.corrections[max(0, bisect_right(self.starts, index) - 1)]

    def views(self, index: int, left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The corrected (left, right) stored views of video frame ``index`` (frames past the last shot: its
        corrections).
        """
        correction = self.shot_of(index)
        if correction.swapped:
            left, right = right, left
        if correction.delay_frames:
            if correction.shot != self.current:
                self.history = deque(maxlen=abs(correction.delay_frames) + 1)
                self.current = correction.shot
            self.history.append((left.copy(), right.copy()))  # the decoder may reuse a frame's buffer
            late = self.history[0]  # |k| frames ago, or the shot's first frame while the shot is younger
            left, right = (late[0], right) if correction.delay_frames > 0 else (left, late[1])
        lut = self.luts.get(correction.shot)
        return left, right if lut is None else apply_lut(right, lut)

    def right_correction(self, index: int) -> np.ndarray | None:
        """The right eye's geometric correction of frame ``index`` (render/align.py), None when none."""
        return self.matrices.get(self.shot_of(index).shot)
