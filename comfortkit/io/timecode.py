"""SMPTE timecode of a file's frames: HH:MM:SS:FF at the file's rate, counted from its start timecode.

Conversions are OpenTimelineIO's ``opentime`` (SMPTE ST 12-1; drop-frame, written with ';', for
29.97 and 59.94 fps). Rates SMPTE does not define (e.g. 15 or 120 fps) count non-drop at the
nearest whole rate. A file's start timecode is the ``timecode`` tag FFmpeg reports for a QuickTime
``tmcd`` track, a Matroska or MXF tag.
"""

from __future__ import annotations

from dataclasses import dataclass

from comfortkit.errors import UserError

DROP_FRAME_RATES = (30000 / 1001, 60000 / 1001)


def is_drop_frame_rate(fps: float) -> bool:
    return any(abs(fps - rate) < 0.01 for rate in DROP_FRAME_RATES)


@dataclass(frozen=True)
class Clock:
    """Frame index (0 = the file's first frame) ↔ timecode. ``start_frames``: the start timecode in frames at
    ``fps``.
    """

    fps: float
    start_frames: int = 0
    drop_frame: bool = False

    @classmethod
    def of_file(cls, fps: float, start_timecode: str | None) -> Clock:
        """The file's clock; without a start timecode it starts at 00:00:00:00 (drop-frame at 29.97/59.94)."""
        drop = is_drop_frame_rate(fps) and (start_timecode is None or ";" in start_timecode or "." in start_timecode)
        clock = cls(fps, 0, drop)
        return cls(fps, clock.frames_of(start_timecode), drop) if start_timecode else clock

    def timecode(self, frame: int) -> str:
        """HH:MM:SS:FF (HH:MM:SS;FF drop-frame) of frame ``frame`` of the file."""
        import opentimelineio as otio

        frames = self.start_frames + int(frame)
        try:
            return otio.opentime.to_timecode(otio.opentime.RationalTime(frames, self.fps), self.fps, self.drop_frame)
        except ValueError:  # not an SMPTE rate: non-drop at the whole rate
            base = max(1, round(self.fps))
            seconds, ff = divmod(frames, base)
            return f"{seconds // 3600 % 24:02d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}:{ff:02d}"

    def frames_of(self, timecode: str) -> int:
        """Frames since 00:00:00:00 of a timecode at this clock's rate (a UserError if it is not one)."""
        import opentimelineio as otio

        try:
            return int(round(otio.opentime.from_timecode(timecode.replace(".", ";"), self.fps).value))
        except ValueError:
            parts = timecode.replace(";", ":").split(":")
            if len(parts) != 4 or not all(p.isdigit() for p in parts):
                raise UserError(f"'{timecode}' is not a timecode (HH:MM:SS:FF).") from None
            h, m, s, f = (int(p) for p in parts)
            return ((h * 60 + m) * 60 + s) * max(1, round(self.fps)) + f

    def frame(self, timecode: str) -> int:
        """The file's frame index at ``timecode`` (negative before the file's start)."""
        return self.frames_of(timecode) - self.start_frames
