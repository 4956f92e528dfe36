"""The analysis in the edit suite's files, through OpenTimelineIO and its adapters.

``report/shots.otio`` (one clip per shot, in the file's timecode; a marker per flagged shot, red for fail, yellow for
warn, named by its first reason), ``report/markers.edl`` (DaVinci Resolve's marker EDL: "Timeline > Import > Timeline
Markers from EDL") and, for reposition, ``report/zdp_nuke.csv`` (the ZDP shift per frame, and each eye's horizontal
move, per shot).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from comfortkit.analysis.result import Analysis
from comfortkit.io.timecode import Clock
from comfortkit.report.tables import csv_text, shot_records
from comfortkit.runtime.writing import atomic_path, write_text_atomic

if TYPE_CHECKING:  # OpenTimelineIO and scipy's solver are imported only where they are used
    import opentimelineio as otio

    from comfortkit.repositioning.zdp import Trajectory

MARKER_COLOURS = {"warn": "YELLOW", "fail": "RED"}
"""Verdict -> OTIO marker colour (Resolve's names: ResolveColorYellow, ResolveColorRed)."""
NUKE_COLUMNS = [
    "shot",
    "start_timecode",
    "end_timecode",
    "frame",
    "timecode",
    "zdp_shift_px",
    "left_shift_px",
    "right_shift_px",
]


def shots_timeline(
    media: Path, clock: Clock, frame_count: int, shots: list[dict], cues: list[dict] | None = None
) -> otio.schema.Timeline:
    """An OTIO timeline of the analysed file: a clip per shot, a marker over each flagged shot; with ``cues``
    (cues.csv's rows) a marker per subtitle cue on the timeline itself.

    ``shots``: records with shot, start_frame, end_frame, verdict, reasons (as report/tables.shot_records).
    """
    import opentimelineio as otio

    rate = clock.fps
    time = lambda frame: otio.opentime.RationalTime(clock.start_frames + frame, rate)  # noqa: E731
    span = lambda first, count: otio.opentime.TimeRange(time(first), otio.opentime.RationalTime(count, rate))  # noqa: E731
    timeline = otio.schema.Timeline(name=media.name, global_start_time=time(0))
    track = otio.schema.Track(name="V1", kind=otio.schema.TrackKind.Video)
    timeline.tracks.append(track)
    for shot in shots:
        length = shot["end_frame"] - shot["start_frame"] + 1
        reference = otio.schema.ExternalReference(
            target_url=media.resolve().as_uri(), available_range=span(0, frame_count)
        )
        clip = otio.schema.Clip(
            name=f"shot {shot['shot']:03d}",
            media_reference=reference,
            source_range=span(shot["start_frame"], length),
            metadata={
                "comfortkit": {
                    "verdict": shot["verdict"],
                    "reasons": list(shot["reasons"]),
                    "worst_frame": shot["worst_frame"],
                }
            },
        )
        if shot["verdict"] in MARKER_COLOURS:
            clip.markers.append(
                otio.schema.Marker(
                    name=shot["reasons"][0],
                    marked_range=span(shot["start_frame"], length),
                    color=getattr(otio.schema.MarkerColor, MARKER_COLOURS[shot["verdict"]]),
                    comment="; ".join(shot["reasons"]),
                    metadata={"comfortkit": {"verdict": shot["verdict"]}},
                )
            )
        track.append(clip)
    for cue in cues or []:
        first = int(round(cue["start_s"] * rate))
        timeline.tracks.markers.append(
            otio.schema.Marker(
                name=f"cue {cue['cue']}: {cue['text']}"[:80],
                marked_range=span(first, max(1, int(round(cue["end_s"] * rate)) - first)),
                color=getattr(otio.schema.MarkerColor, MARKER_COLOURS.get(cue["verdict"], "CYAN")),
                comment=cue["reasons"],
                metadata={
                    "comfortkit": {k: cue[k] for k in ("cue", "part", "disparity_pct", "scene_front_pct", "verdict")}
                },
            )
        )
    return timeline


def write_shots_otio(
    path: Path, media: Path, clock: Clock, frame_count: int, shots: list[dict], cues: list[dict] | None = None
) -> Path:
    import opentimelineio as otio

    with atomic_path(path) as temporary:
        otio.adapters.write_to_file(
            shots_timeline(media, clock, frame_count, shots, cues), str(temporary), adapter_name="otio_json"
        )
    return path


def markers_edl(title: str, clock: Clock, shots: list[dict]) -> str:
    """Resolve's marker EDL: one event per flagged shot at its first frame, ``|C:colour |M:name |D:frames``."""
    mode = "DROP FRAME" if clock.drop_frame else "NON-DROP FRAME"
    lines = [f"TITLE: {title}", f"FCM: {mode}", ""]
    flagged = [s for s in shots if s["verdict"] in MARKER_COLOURS]
    for event, shot in enumerate(flagged, start=1):
        tc_in, tc_out = clock.timecode(shot["start_frame"]), clock.timecode(shot["start_frame"] + 1)
        colour = MARKER_COLOURS[shot["verdict"]].capitalize()
        name = shot["reasons"][0].replace("|", "/")
        length = shot["end_frame"] - shot["start_frame"] + 1
        lines.append(f"{event:03d}  001      V     C        {tc_in} {tc_out} {tc_in} {tc_out}  ")
        lines.append(f" |C:ResolveColor{colour} |M:shot {shot['shot']:03d} {name} |D:{length}")
        lines.append("")
    return "\n".join(lines)


def zdp_nuke_csv(plan: Trajectory, clock: Clock) -> str:
    """Per video frame: the shot, its timecode in/out, Δ (px at the per-eye width) and each eye's move.

    The left view moves by −Δ/2 and the right by +Δ/2 (d_new = d_old − Δ): a compositor's
    per-eye Transform translate.x keyframes.
    """
    shots = np.asarray(plan.shot)
    starts = np.flatnonzero(np.r_[True, shots[1:] != shots[:-1]])  # shots are runs of frames
    ends = np.r_[starts[1:], len(shots)] - 1
    rows = []
    for first, last in zip(starts, ends):
        tc_in, tc_out = clock.timecode(int(first)), clock.timecode(int(last))
        for frame in range(first, last + 1):
            shift = float(plan.shift_px[frame])
            rows.append([int(shots[frame]), tc_in, tc_out, frame, clock.timecode(frame), shift, -shift / 2, shift / 2])
    return csv_text(NUKE_COLUMNS, rows)


def write_editorial(
    analysis: Analysis, report_dir: Path, plan: Trajectory | None = None, cues: list[dict] | None = None
) -> list[Path]:
    """report/shots.otio and report/markers.edl of an analysis; with a reposition ``plan`` also report/zdp_nuke.csv;
    with ``cues`` (cues.csv's rows) a marker per cue in shots.otio."""
    media, clock, shots = analysis.source.info.path, analysis.clock, shot_records(analysis)
    paths = [
        write_shots_otio(report_dir / "shots.otio", media, clock, analysis.frame_count, shots, cues),
        report_dir / "markers.edl",
    ]
    write_text_atomic(paths[1], markers_edl(media.name, clock, shots))
    if plan is not None:
        paths.append(report_dir / "zdp_nuke.csv")
        write_text_atomic(paths[-1], zdp_nuke_csv(plan, clock))
    return paths
