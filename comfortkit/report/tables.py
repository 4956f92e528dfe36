"""The analysis as tables: frames.csv, shots.csv and summary.json (each written atomically)."""

from __future__ import annotations

import csv
import io
import json
import math
import platform
from dataclasses import asdict, fields
from pathlib import Path

import numpy as np

from comfortkit import __version__
from comfortkit.comfort.frame_stats import share_below_pct
from comfortkit.comfort.scoring import VERDICTS, ShotScore, worst_verdict
from comfortkit.pipeline import Analysis
from comfortkit.writing import write_text_atomic

def _number(value) -> str:
    if isinstance(value, (float, np.floating)):
        return "" if not math.isfinite(value) else f"{value:.4f}"
    return str(value)


def csv_text(header: list[str], rows) -> str:
    """CSV with a header row; floats to 4 decimals, non-finite values as empty cells."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([[_number(v) for v in row] for row in rows])
    return buffer.getvalue()


def frames_csv(analysis: Analysis) -> str:
    """One row per analysed frame: percentiles (%W), parallax angles (deg), shares (0..1)."""
    table = analysis.frames
    display = analysis.display
    header = ["frame", "time_s", "shot", "disp_p1_pct", "disp_p5_pct", "disp_p50_pct", "disp_p95_pct", "disp_p99_pct",
              "behind_share", "valid_share", "angle_p1_deg", "angle_p99_deg", "divergent_share", "window_left_share", "window_right_share", "range_edge_share"]
    angle_p1 = display.parallax_angle_deg(table.disp_p1_pct)
    angle_p99 = display.parallax_angle_deg(table.disp_p99_pct)
    divergent = [float(share_below_pct(s.histogram, -display.divergence_pct)[0]) for s in analysis.frame_stats]  # one frame at a time: memory flat
    rows = []
    for i in range(len(table.frame)):
        rows.append([int(table.frame[i]), table.time_s[i], int(table.shot[i]), table.disp_p1_pct[i], table.disp_p5_pct[i],
                     table.disp_p50_pct[i], table.disp_p95_pct[i], table.disp_p99_pct[i], table.behind_share[i],
                     table.valid_share[i], angle_p1[i], angle_p99[i], divergent[i],
                     table.window_left_share[i], table.window_right_share[i], table.range_edge_share[i]])
    return csv_text(header, rows)


SHOT_COLUMNS = [f.name for f in fields(ShotScore)]


def shots_csv(shots: list[ShotScore]) -> str:
    """One row per shot; ``reasons`` joined with '; '."""
    rows = [[getattr(s, c) if c != "reasons" else "; ".join(s.reasons) for c in SHOT_COLUMNS] for s in shots]
    return csv_text(SHOT_COLUMNS, rows)


def summary(analysis: Analysis) -> dict:
    """Everything needed to reproduce and read the run, with per-shot verdicts."""
    import av
    import cv2

    source = analysis.source
    settings = analysis.settings
    verdicts = [s.verdict for s in analysis.shots]
    clean = lambda v: None if isinstance(v, float) and not math.isfinite(v) else v  # noqa: E731
    return {
        "input": str(source.info.path),
        "right": str(source.right_info.path) if source.right_info else None,
        "video": {"frame_width_px": source.info.frame_width, "frame_height_px": source.info.frame_height,
                  "fps": source.info.fps, "frame_count": analysis.frame_count, "codec": source.info.codec},
        "layout": {"name": source.layout.name, "description": source.layout.description, "how": source.layout_reason,
                   "swap_eyes": source.swap_eyes, "eye_width_px": source.eye_width_px, "eye_height_px": source.eye_height_px},
        "display": asdict(analysis.display) | {"divergence_pct": analysis.display.divergence_pct},
        "budget": {k: clean(v) for k, v in asdict(analysis.limits).items()},
        "matcher": {"name": settings.matcher, "matching_width_px": settings.matching_width_px,
                    "search_min_px": analysis.search_range_px.min_px, "search_max_px": analysis.search_range_px.max_px},
        "analysis_fps": settings.analysis_fps,
        "analysed_frames": len(analysis.frame_stats),
        "decode_errors": analysis.decode_errors,
        "missing_frames": [list(r) for r in analysis.missing_frames],
        "verdict": worst_verdict(verdicts),
        "counts": {v: verdicts.count(v) for v in VERDICTS},
        "shots": [{k: clean(v) for k, v in asdict(s).items()} for s in analysis.shots],
        "versions": {"comfortkit": __version__, "python": platform.python_version(), "numpy": np.__version__,
                     "opencv": cv2.__version__, "av": av.__version__},
    }


def write_tables(analysis: Analysis, out_dir: Path) -> list[Path]:
    paths = [out_dir / "frames.csv", out_dir / "shots.csv", out_dir / "summary.json"]
    write_text_atomic(paths[0], frames_csv(analysis))
    write_text_atomic(paths[1], shots_csv(analysis.shots))
    write_text_atomic(paths[2], json.dumps(summary(analysis), indent=2, default=_json_default) + "\n")
    return paths


def _json_default(value):
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(type(value))
