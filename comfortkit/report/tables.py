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
from comfortkit.qc.shot import COLUMNS as QC_COLUMNS, ShotQC
from comfortkit.qc.verdicts import qc_terms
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
    divergent = share_below_pct(np.stack([s.histogram for s in analysis.frame_stats]), -display.divergence_pct) if len(table.frame) else []
    rows = []
    for i in range(len(table.frame)):
        rows.append([int(table.frame[i]), table.time_s[i], int(table.shot[i]), table.disp_p1_pct[i], table.disp_p5_pct[i],
                     table.disp_p50_pct[i], table.disp_p95_pct[i], table.disp_p99_pct[i], table.behind_share[i],
                     table.valid_share[i], angle_p1[i], angle_p99[i], divergent[i],
                     table.window_left_share[i], table.window_right_share[i], table.range_edge_share[i]])
    if analysis.qc_frames:
        header, rows = header + QC_FRAME_COLUMNS, [row + [getattr(q, c) for c in QC_FRAME_COLUMNS] for row, q in zip(rows, analysis.qc_frames)]
    return csv_text(header, rows)


SHOT_COLUMNS = [f.name for f in fields(ShotScore)]
QC_FRAME_COLUMNS = ["vertical_px", "vertical_p95_px", "roll_deg", "scale_pct", "keystone", "luma_ratio", "colour_delta_e2000",
                    "sharpness_ratio", "feature_matches", "order_votes_in", "order_votes_swapped"]
QC_SHOT_COLUMNS = QC_COLUMNS


def shots_csv(shots: list[ShotScore], qc_shots: list[ShotQC] | None = None) -> str:
    """One row per shot; ``reasons`` joined with '; '; with QC its pooled measures and ``qc_terms`` (MovieLabs)."""
    rows = [[getattr(s, c) if c != "reasons" else "; ".join(s.reasons) for c in SHOT_COLUMNS] for s in shots]
    if not qc_shots:
        return csv_text(SHOT_COLUMNS, rows)
    cell = lambda v: "" if v is None else str(v).lower() if isinstance(v, bool) else v  # noqa: E731
    rows = [row + [cell(getattr(q, c)) for c in QC_SHOT_COLUMNS] + [qc_terms(s.reasons)] for row, s, q in zip(rows, shots, qc_shots)]
    return csv_text(SHOT_COLUMNS + QC_SHOT_COLUMNS + ["qc_terms"], rows)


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
        "qc": {"limits": asdict(settings.qc_limits), "eye_height_px": source.eye_height_px,
               "shots": [{k: clean(v) for k, v in asdict(q).items()} for q in analysis.qc_shots]} if settings.qc else None,
        "versions": {"comfortkit": __version__, "python": platform.python_version(), "numpy": np.__version__,
                     "opencv": cv2.__version__, "av": av.__version__},
    }


def write_tables(analysis: Analysis, out_dir: Path) -> list[Path]:
    paths = [out_dir / "frames.csv", out_dir / "shots.csv", out_dir / "summary.json"]
    write_text_atomic(paths[0], frames_csv(analysis))
    write_text_atomic(paths[1], shots_csv(analysis.shots, analysis.qc_shots))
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
