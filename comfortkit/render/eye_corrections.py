"""The eye corrections of a shot and their per-frame application in the render loop (planned from the QC by
``comfortkit.repositioning.corrections``).

Per decoded frame, in this order: eyes swapped back, the early eye delayed by whole frames (a
short history of the shot's stored views; the shot's first frame is repeated until the history is
long enough), the right eye colour-matched; the geometry goes to render/hit.py's warp as a matrix.
"""

from __future__ import annotations

from bisect import bisect_right
from collections import deque
from dataclasses import dataclass

import numpy as np

from comfortkit.render.align import correction_matrix
from comfortkit.render.colour_match import apply_lut, colour_lut


@dataclass(frozen=True)
class ShotCorrection:
    """What is done to one shot's eyes.

    ``vertical_px``, ``roll_deg``, ``scale_pct``: the measured error removed (qc/geometry.py's model;
    of the first stored eye relative to the second when ``swapped``); ``colour_gain``/``colour_offset``:
    applied to the (final) right eye in linear light; ``delay_frames``: + = the right eye was late and
    the left eye is delayed by that many frames, - = the right eye is delayed.
    """

    shot: int
    start_frame: int
    end_frame: int
    vertical_px: float = 0.0
    roll_deg: float = 0.0
    scale_pct: float = 0.0
    colour_gain: tuple[float, float, float] = (1.0, 1.0, 1.0)
    colour_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    swapped: bool = False
    delay_frames: int = 0
    notes: tuple[str, ...] = ()

    @property
    def warps(self) -> bool:
        return any((self.vertical_px, self.roll_deg, self.scale_pct))

    @property
    def grades(self) -> bool:
        return self.colour_gain != (1.0, 1.0, 1.0) or self.colour_offset != (0.0, 0.0, 0.0)

    @property
    def repeated_frames(self) -> int:
        """Frames of the delayed eye that repeat the shot's first frame of that eye."""
        return min(abs(self.delay_frames), self.end_frame - self.start_frame + 1)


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
