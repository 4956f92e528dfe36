"""cues.csv: one row per cue part, fixed columns (scripts rely on the names), depths in comfortkit's sign (+ in
front of the screen) and in %W of the eye width and px at it."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from comfortkit.io.timecode import Clock
from comfortkit.runtime.writing import atomic_path
from comfortkit.subtitling.placement import PlacedCue

COLUMNS = (
    "cue",
    "part",
    "start_s",
    "end_s",
    "start_timecode",
    "end_timecode",
    "text",
    "box_x_px",
    "box_y_px",
    "box_w_px",
    "box_h_px",
    "scene_front_pct",
    "disparity_pct",
    "disparity_px",
    "margin_pct",
    "verdict",
    "reasons",
)


def cue_rows(placed: list[PlacedCue], eye_width_px: int, eye_height_px: int, clock: Clock) -> list[dict]:
    """cues.csv's rows: a cue part's front-most depth where it moves (disparity_*), the picture's front in its box."""
    rows = []
    for item in placed:
        x, y, w, h = item.box.px(eye_width_px, eye_height_px)
        nearest = float(item.disparity_pct.max())
        rows.append(
            {
                "cue": item.cue.number,
                "part": item.part,
                "start_s": round(item.start_s, 3),
                "end_s": round(item.end_s, 3),
                "start_timecode": clock.timecode(int(item.frames[0])),
                "end_timecode": clock.timecode(int(item.frames[-1]) + 1),
                "text": item.cue.text.replace("\n", " / "),
                "box_x_px": x,
                "box_y_px": y,
                "box_w_px": w,
                "box_h_px": h,
                "scene_front_pct": _rounded(item.scene_front_pct, 3),
                "disparity_pct": round(nearest, 3),
                "disparity_px": round(nearest * eye_width_px / 100.0, 2),
                "margin_pct": _rounded(item.margin_pct, 3),
                "verdict": item.verdict,
                "reasons": "; ".join(item.reasons),
            }
        )
    return rows


def _rounded(value: float, digits: int) -> float | None:
    """``value`` rounded; None (an empty cell, null in the report) where it was not measured."""
    return None if math.isnan(value) else round(value, digits)


def write_cue_table(rows: list[dict], path: Path) -> Path:
    with atomic_path(path) as temporary, temporary.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    return path
