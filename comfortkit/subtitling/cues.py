"""A subtitle cue as comfortkit reads it: its times, its text, the box it covers on the picture and the depth a file
may already give it (comfortkit's sign: disparity d = x_L - x_R in %W of the eye width, + in front of the screen)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Box:
    """A rectangle on the eye's picture as fractions of its width and height (0..1, origin top left)."""

    x: float
    y: float
    w: float
    h: float

    def px(self, width_px: int, height_px: int) -> tuple[int, int, int, int]:
        """(x, y, w, h) in whole px of a ``width_px`` x ``height_px`` picture, clipped to it (at least 1 px)."""
        x0 = min(max(int(round(self.x * width_px)), 0), width_px - 1)
        y0 = min(max(int(round(self.y * height_px)), 0), height_px - 1)
        x1 = min(max(int(round((self.x + self.w) * width_px)), x0 + 1), width_px)
        y1 = min(max(int(round((self.y + self.h) * height_px)), y0 + 1), height_px)
        return x0, y0, x1 - x0, y1 - y0

    def at_top(self, top_margin: float) -> Box:
        """The same box moved to ``top_margin`` (a fraction of the height) below the picture's top edge."""
        return Box(self.x, top_margin, self.w, self.h)


@dataclass(frozen=True)
class Cue:
    """One subtitle event: ``start_s``..``end_s`` (s from the film's first frame), its plain text (lines joined by
    newlines) and the box it covers; ``disparity_pct`` is the depth the file gives it (None: it gives none)."""

    number: int
    """1-based, in the order the cues start."""
    start_s: float
    end_s: float
    text: str
    box: Box
    box_estimated: bool
    """True where the format gives no region and the box was estimated from the text (box.py)."""
    disparity_pct: float | None = None
    font_size: float = 0.0
    """Font size as a fraction of the picture height (what the box estimate and a burn-in use)."""

    def frames(self, fps: float, frame_count: int) -> np.ndarray:
        """The film frames the cue is shown on: those whose display starts within [start, end) (s)."""
        first = max(0, math.ceil(self.start_s * fps - 1e-6))
        last = min(frame_count - 1, math.ceil(self.end_s * fps - 1e-6) - 1)
        return np.arange(first, last + 1)


@dataclass(frozen=True)
class SubtitleFile:
    """The cues of a subtitle file and the name of its format, in the order the cues start."""

    cues: list[Cue]
    format: str
    carries_depth: bool
    """Whether the file gives any cue a depth (tts:disparity, Zposition, an offset file)."""
    warnings: list[str] = field(default_factory=list)
    """What was noticed about the cues against the film (e.g. a cue that runs past its end)."""
