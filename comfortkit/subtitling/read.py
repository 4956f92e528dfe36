"""Any subtitle file comfortkit reads, by its suffix (and an .xml file by its root element), with the depth an
.ofs file gives its cues."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from comfortkit.errors import UserError
from comfortkit.subtitling.cues import SubtitleFile
from comfortkit.subtitling.dcdm import is_dcdm, read_dcdm
from comfortkit.subtitling.text_formats import TEXT_SUFFIXES, read_text_subtitles
from comfortkit.subtitling.ttml import read_ttml

TTML_SUFFIXES = (".ttml", ".dfxp", ".imsc")
SUFFIXES = (*TEXT_SUFFIXES, *TTML_SUFFIXES, ".xml")


def read_subtitles(path: str | Path, aspect: float) -> SubtitleFile:
    """The cues of ``path`` on a picture ``aspect`` (width / height) wide; one sentence for a file that cannot be
    read."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"Subtitle file '{path}' does not exist.")
    suffix = path.suffix.lower()
    if suffix in TEXT_SUFFIXES:
        subtitles = read_text_subtitles(path, aspect)
    elif suffix in TTML_SUFFIXES or (suffix == ".xml" and not is_dcdm(path)):
        subtitles = read_ttml(path, aspect)
    elif suffix == ".xml":
        subtitles = read_dcdm(path, aspect)
    else:
        raise UserError(f"'{path}' is not a subtitle file comfortkit reads ({', '.join(SUFFIXES)}).")
    if not subtitles.cues:
        raise UserError(f"The subtitle file '{path}' holds no cue with text.")
    return subtitles


def with_offsets(subtitles: SubtitleFile, offsets_pct: np.ndarray, fps: float) -> SubtitleFile:
    """The cues with the depth of a 3D-plane file's frames (the front-most of the frames each cue is on)."""
    cues = []
    for cue in subtitles.cues:
        shown = offsets_pct[cue.frames(fps, len(offsets_pct))]
        if not np.isfinite(shown).any():
            raise UserError(f"The 3D-plane file gives no depth for cue {cue.number} ({cue.start_s:.3f} s).")
        cues.append(replace(cue, disparity_pct=float(np.nanmax(shown))))
    return replace(subtitles, cues=cues, carries_depth=True)
