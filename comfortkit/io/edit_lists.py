"""Cut lists from the edit suite, through OpenTimelineIO and its adapters: a CMX 3600 EDL, FCP 7 XML, FCP X XML or
OTIO file gives the cut points of the edit.

The file analysed is the edit's export, so each event's *record* timecode (not its source timecode) is a cut, mapped to
the file's frames at the file's rate: frame = record - the file's start timecode, or - the edit's own start when the
file has no timecode or the edit no record start (FCP X XML: its adapter drops the sequence's tcStart).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from comfortkit.errors import UserError
from comfortkit.io.timecode import Clock

if TYPE_CHECKING:
    import opentimelineio as otio

EDIT_SUFFIXES = {".edl": "cmx_3600", ".xml": "fcp_xml", ".fcpxml": "fcpx_xml", ".otio": "otio_json"}
"""File suffix -> OpenTimelineIO adapter (an .xml whose root is <fcpxml> is read as FCP X)."""


def _adapter_for(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix == ".xml" and "<fcpxml" in path.read_text(errors="replace")[:2000]:
        return "fcpx_xml"
    return EDIT_SUFFIXES[suffix]


def read_edit_cuts(path: str | Path, clock: Clock) -> list[int]:
    """Cut frames (first frame of each shot after the first, 0-based in the file) of an edit's video tracks."""
    import opentimelineio as otio

    path = Path(path)
    adapter = _adapter_for(path)
    options = {"rate": clock.fps} if adapter == "cmx_3600" else {}
    try:
        timeline = otio.adapters.read_from_file(str(path), adapter_name=adapter, **options)
    except Exception as error:  # the adapters raise their own error classes, and ValueError/KeyError on bad input
        raise UserError(f"Cannot read the edit '{path}' as {adapter} ({error.__class__.__name__}: {error}).") from None
    if isinstance(timeline, otio.schema.SerializableCollection):
        timeline = next(iter(timeline.find_children(descended_from_type=otio.schema.Timeline)), None)
    if not isinstance(timeline, otio.schema.Timeline) or not timeline.video_tracks():
        raise UserError(f"The edit '{path}' holds no video track.")
    items = [
        (track, item)
        for track in timeline.video_tracks()
        for item in track
        if isinstance(item, (otio.schema.Clip, otio.schema.Gap))
    ]
    if not items:
        raise UserError(f"The edit '{path}' holds no clip.")
    starts_s = [_record_start_s(timeline, track, item) for track, item in items]
    edit_start_known = timeline.global_start_time is not None or any(
        track.source_range is not None for track, _ in items
    )
    if clock.start_frames and edit_start_known:
        origin_s = clock.start_frames / clock.fps
        if max(starts_s) < origin_s:
            first = clock.timecode(int(round((min(starts_s) - origin_s) * clock.fps)))
            raise UserError(
                f"The edit '{path}' starts at {first} and its last event starts before the file's start timecode "
                f"{clock.timecode(0)}: is it the edit of another file?"
            )
    else:  # no timecode, or the edit has no record start (FCP X XML through its adapter): the edit starts at frame 0
        origin_s = min(starts_s)
    frames = sorted({int(round((s - origin_s) * clock.fps)) for s in starts_s})
    return [f for f in frames if f > 0]


def _record_start_s(timeline: otio.schema.Timeline, track: otio.schema.Track, item: otio.core.Item) -> float:
    """Where ``item`` starts on the edit's record timecode (s): the timeline's start + its place on the trimmed
    track.
    """
    start = item.range_in_parent().start_time
    if track.source_range is not None:
        start = start - track.source_range.start_time
    if timeline.global_start_time is not None:
        start = start + timeline.global_start_time.rescaled_to(start.rate)
    return start.to_seconds()
