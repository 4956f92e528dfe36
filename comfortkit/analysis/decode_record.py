"""The outcome of one whole decode pass, kept in the cache as decode.json so a re-run need not decode again."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field


@dataclass(frozen=True)
class DecodeRecord:
    """Frame count, presentation times, detected cuts, decode problems and the QC eye signals of a decode pass."""

    frame_count: int
    frame_times_s: list[float | None]
    """Presentation time (s, rounded to µs) of every frame index, None where a frame was lost."""
    cut_frames: list[int]
    """First frame of each detected new shot."""
    errors: list[str]
    missing_frames: list[tuple[int, int]]
    """(first, last) frame index of each run of frames that could not be decoded."""
    comfortkit: str
    """Version that decoded."""
    eye_signals: dict | None = None
    """``qc.motion.EyeSignals.record()``; None with QC off."""
    warnings: list[str] = field(default_factory=list)
    """How the pass went, for the run's warnings (e.g. segments that fell back to one pass, and why)."""

    def to_json(self) -> str:
        return json.dumps(asdict(self))

    @classmethod
    def from_json(cls, text: str) -> DecodeRecord | None:
        """The record, or None for one this version cannot read (damaged, or written before a field existed)."""
        try:
            values = json.loads(text)
            record = cls(**values)
        except (ValueError, TypeError):
            return None
        return cls(**values | {"missing_frames": [tuple(run) for run in record.missing_frames]})
