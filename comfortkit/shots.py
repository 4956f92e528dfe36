"""Shots: cut detection with PySceneDetect's detectors fed the frames we already decode, or a cut list."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scenedetect import ContentDetector
from scenedetect.common import FrameTimecode

from comfortkit.editorial import EDIT_SUFFIXES, read_edit_cuts
from comfortkit.errors import UserError
from comfortkit.timecode import Clock

CUT_DETECTOR_WIDTH_PX = 160
"""Frames are shrunk to about this width per eye before cut detection: cuts are global changes
(PySceneDetect itself downscales a 1920-px frame to 274 px by default)."""


@dataclass(frozen=True)
class Shot:
    """Frames ``start_frame`` … ``end_frame`` (0-based, inclusive); shots are numbered from 1."""

    shot: int
    start_frame: int
    end_frame: int


class CutDetector:
    """PySceneDetect's ContentDetector (HSV + luma change between frames), one frame at a time.

    ``threshold`` and ``min_shot_frames`` are ContentDetector's ``threshold`` and ``min_scene_len``.
    """

    def __init__(self, fps: float, threshold: float = 27.0, min_shot_frames: int = 15):
        self.fps = fps
        self._detector = ContentDetector(threshold=threshold, min_scene_len=min_shot_frames)
        self.cut_frames: list[int] = []

    def feed(self, index: int, bgr: np.ndarray) -> None:
        """One frame (BGR, small: about CUT_DETECTOR_WIDTH_PX wide), in index order."""
        cuts = self._detector.process_frame(FrameTimecode(index, fps=self.fps), bgr)
        self.cut_frames.extend(int(c.frame_num) for c in cuts if int(c.frame_num) > 0)


def read_cut_list(path: str | Path, clock: Clock | None = None) -> list[int]:
    """Cut frames (first frame of each new shot, 0-based) from a file with one number per line, or
    from an edit (.edl, .xml, .fcpxml, .otio: editorial.py) mapped to the file's frames by ``clock``.

    Blank lines and lines starting with '#' are ignored.
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(f"Cut list '{path}' does not exist.")
    if path.suffix.lower() in EDIT_SUFFIXES:
        if clock is None:
            raise ValueError("an edit's cut points need the analysed file's clock (rate and start timecode)")
        return read_edit_cuts(path, clock)
    cuts = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        if not text.isdigit():
            raise UserError(f"Line {number} of cut list '{path}' is '{text}', not a frame number.")
        cuts.append(int(text))
    return sorted(set(c for c in cuts if c > 0))


def shots_from_cuts(cut_frames: list[int], frame_count: int) -> list[Shot]:
    """Shots covering frames 0 … frame_count-1, split at each cut inside that range."""
    starts = [0] + [c for c in sorted(set(cut_frames)) if 0 < c < frame_count]
    ends = starts[1:] + [frame_count]
    return [Shot(i + 1, start, end - 1) for i, (start, end) in enumerate(zip(starts, ends))]
