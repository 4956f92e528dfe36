"""Shots: cut detection with PySceneDetect's detectors fed the frames we already decode, or a cut list."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scenedetect import ContentDetector
from scenedetect.common import FrameTimecode
from scenedetect.detector import FlashFilter

from comfortkit.constants import CUT_THRESHOLD
from comfortkit.errors import UserError
from comfortkit.io.edit_lists import EDIT_SUFFIXES, read_edit_cuts
from comfortkit.io.timecode import Clock

CUT_DETECTOR_WIDTH_PX = 160
"""Frames are shrunk to about this width per eye before cut detection: cuts are global changes
(PySceneDetect itself downscales a 1920-px frame to 274 px by default)."""


@dataclass(frozen=True)
class Shot:
    """Frames ``start_frame`` … ``end_frame`` (0-based, inclusive); shots are numbered from 1."""

    shot: int
    start_frame: int
    end_frame: int


MIN_SHOT_FRAMES = 15
"""ContentDetector's ``min_scene_len``: the shortest shot a detected cut may leave."""


class CutDetector:
    """PySceneDetect's ContentDetector (HSV + luma change between frames), one frame at a time.

    ``threshold`` and ``min_shot_frames`` are ContentDetector's ``threshold`` and ``min_scene_len``.
    """

    def __init__(self, fps: float, threshold: float = CUT_THRESHOLD, min_shot_frames: int = MIN_SHOT_FRAMES):
        self.fps = fps
        self._detector = ContentDetector(
            threshold=threshold, min_scene_len=min_shot_frames, filter_mode=FlashFilter.Mode.MERGE
        )
        self.cut_frames: list[int] = []

    def feed(self, index: int, bgr: np.ndarray) -> None:
        """One frame (BGR, small: about CUT_DETECTOR_WIDTH_PX wide), in index order."""
        cuts = self._detector.process_frame(FrameTimecode(index, fps=self.fps), bgr)
        self.cut_frames.extend(int(c.frame_num) for c in cuts if int(c.frame_num) > 0)

    @classmethod
    def changes(cls, fps: float, threshold: float = CUT_THRESHOLD) -> CutDetector:
        """A detector without a shortest shot: ``cut_frames`` lists every frame whose change from the
        previous fed frame reaches ``threshold`` (what ``cuts_from_changes`` turns into cuts)."""
        return cls(fps, threshold, min_shot_frames=0)


def cuts_from_changes(
    fps: float, frames: list[int], changed: set[int], min_shot_frames: int = MIN_SHOT_FRAMES
) -> list[int]:
    """The cuts CutDetector finds when fed ``frames`` in order, from the frames whose change reached
    the threshold (``CutDetector.changes``): PySceneDetect's FlashFilter as ContentDetector applies it.

    So a video cut into segments (segments.py) gets exactly the cuts of one pass over it.
    """
    flashes = FlashFilter(mode=FlashFilter.Mode.MERGE, length=min_shot_frames)
    cuts = [
        int(c.frame_num) for index in frames for c in flashes.filter(FrameTimecode(index, fps=fps), index in changed)
    ]
    return [c for c in cuts if c > 0]


MAX_FRAME_DIGITS = 12
"""A frame number longer than this (a million hours at 240 fps) is a typo, not a frame."""


def read_cut_list(path: str | Path, clock: Clock | None = None) -> list[int]:
    """Cut frames (first frame of each new shot, 0-based, sorted, no duplicates) from a cut-list file.

    An edit (.edl, .xml, .fcpxml, .otio: io/edit_lists.py) is mapped to the file's frames by ``clock``.
    Plain text: one frame number (ASCII digits) per line; blank lines and lines starting with '#'
    are ignored. Anything else, or a file that is not UTF-8 text, is a UserError naming the line.
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(f"Cut list '{path}' does not exist.")
    if path.suffix.lower() in EDIT_SUFFIXES:
        if clock is None:
            raise UserError(
                f"The edit '{path}' needs a video input to map its timecodes to frames; "
                "give a plain cut list with --sample."
            )
        return read_edit_cuts(path, clock)
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as error:
        raise UserError(f"Cannot read cut list '{path}' ({error.strerror or error}).") from None
    except UnicodeDecodeError:
        raise UserError(f"Cut list '{path}' is not UTF-8 text; give one frame number per line.") from None
    cuts = []
    for number, line in enumerate(text.splitlines(), start=1):
        entry = line.strip()
        if not entry or entry.startswith("#"):
            continue
        if not (entry.isascii() and entry.isdigit() and len(entry) <= MAX_FRAME_DIGITS):
            raise UserError(
                f"Line {number} of cut list '{path}' is {entry[:40]!r}, not a frame number (0-based, digits 0-9)."
            )
        cuts.append(int(entry))
    return sorted(set(c for c in cuts if c > 0))


def shots_from_cuts(cut_frames: list[int], frame_count: int) -> list[Shot]:
    """Shots covering frames 0 … frame_count-1, split at each cut inside that range."""
    starts = [0] + [c for c in sorted(set(cut_frames)) if 0 < c < frame_count]
    ends = starts[1:] + [frame_count]
    return [Shot(i + 1, start, end - 1) for i, (start, end) in enumerate(zip(starts, ends))]
