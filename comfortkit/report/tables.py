"""The analysis as tables: frames.csv, shots.csv and summary.json (each written atomically)."""

from __future__ import annotations

import csv
import io
import json
import math
import platform
from collections.abc import Iterable
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np

from comfortkit.analysis.result import Analysis
from comfortkit.comfort.scoring import VERDICTS, ShotScore, worst_verdict
from comfortkit.display import HeadsetDisplay
from comfortkit.qc.shot import COLUMNS as QC_COLUMNS
from comfortkit.qc.verdicts import qc_terms
from comfortkit.runtime.writing import write_text_atomic
from comfortkit.version import package_version


def _number(value: object) -> str:
    if isinstance(value, (float, np.floating)):
        return "" if not math.isfinite(value) else f"{value:.4f}"
    return str(value)


def csv_text(header: list[str], rows: Iterable[Iterable[object]]) -> str:
    """CSV with a header row; floats to 4 decimals, non-finite values as empty cells."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([[_number(v) for v in row] for row in rows])
    return buffer.getvalue()


def frame_columns(analysis: Analysis) -> dict[str, list]:
    """The analysed frames as columns, in frames.csv's order (analysis/statistics.py), then the latitude bands
    of equirectangular input. The one source of frames.csv and the HTML report."""
    table = analysis.frames
    columns = {s.name: list(table.columns[s.name]) for s in table.statistics()}
    bands = _latitude_bands(analysis)  # equirectangular input: per-latitude p1/p99 (%W)
    for name in bands[0] if bands else ():
        columns[name] = [band[name] for band in bands]
    return columns


def frames_csv(analysis: Analysis) -> str:
    """One row per analysed frame (``frame_columns``)."""
    columns = frame_columns(analysis)
    return csv_text(list(columns), zip(*columns.values()))


def _latitude_bands(analysis: Analysis) -> list[dict[str, float]]:
    """Equirectangular input: per analysed frame, p1/p99 (%W, cos-scaled) per latitude band, poles included,
    from the coarse disparity map cached per frame; [] for flat input."""
    from comfortkit.io.spherical import latitude_band_percentiles, latitude_range

    latitudes = latitude_range(analysis.source.field_of_view)  # as the analysis took it: None for flat input
    if latitudes is None:
        return []
    bands = []
    for index in analysis.frames.frame:
        preview = analysis.cache.load_preview(int(index))
        disparity_pct = preview[1] if preview is not None else np.full((1, 1), np.nan, np.float32)
        bands.append(latitude_band_percentiles(disparity_pct, latitudes))
    return bands


def _latitude_summary(analysis: Analysis) -> dict | None:
    """How equirectangular input was handled, and each band's median over frames of its p1/p99 (%W and deg)."""
    from comfortkit.io.spherical import LATITUDE_BANDS_DEG, POLE_MASK_LATITUDE_DEG, band_name

    bands = _latitude_bands(analysis)
    if not bands:
        return None
    out: dict[str, Any] = {
        "handling": "disparity scaled by cos(latitude) (true angle at every latitude); rows beyond "
        f"±{POLE_MASK_LATITUDE_DEG:g}° masked out of every statistic but these bands",
        "pole_mask_latitude_deg": POLE_MASK_LATITUDE_DEG,
        "bands": [],
    }
    for south, north in LATITUDE_BANDS_DEG:
        name = band_name(south, north)
        row: dict[str, float | None] = {"south_deg": south, "north_deg": north}
        for p in (1, 99):
            values = np.array([b[f"lat_{name}_p{p}_pct"] for b in bands])
            median = float(np.nanmedian(values)) if np.isfinite(values).any() else None
            row[f"median_p{p}_pct"] = median
            row[f"median_p{p}_deg"] = (
                None
                if median is None
                else float(analysis.display.parallax_angle_deg(median))
                if isinstance(analysis.display, HeadsetDisplay)
                else None
            )
        out["bands"].append(row)
    return out


SHOT_COLUMNS = [f.name for f in fields(ShotScore)]
SHOT_COLUMNS[SHOT_COLUMNS.index("end_s") + 1 : SHOT_COLUMNS.index("end_s") + 1] = ["start_timecode", "end_timecode"]


def shot_records(analysis: Analysis) -> list[dict]:
    """One dict per shot (SHOT_COLUMNS; ``reasons`` a tuple); timecodes of the first and last frame (inclusive).

    The one source of shots.csv and the HTML report.
    """
    clock = analysis.clock
    return [
        asdict(s) | {"start_timecode": clock.timecode(s.start_frame), "end_timecode": clock.timecode(s.end_frame)}
        for s in analysis.shots
    ]


def shots_csv(analysis: Analysis) -> str:
    """One row per shot (SHOT_COLUMNS); ``reasons`` and ``notes`` joined with '; '; with QC its pooled measures and
    ``qc_terms`` (MovieLabs).
    """
    records = shot_records(analysis)
    rows = [[r[c] if c not in ("reasons", "notes") else "; ".join(r[c]) for c in SHOT_COLUMNS] for r in records]
    if not analysis.qc_shots:
        return csv_text(SHOT_COLUMNS, rows)
    cell = lambda v: "" if v is None else str(v).lower() if isinstance(v, bool) else v  # noqa: E731
    rows = [
        row + [cell(getattr(q, c)) for c in QC_COLUMNS] + [qc_terms(r["reasons"])]
        for row, r, q in zip(rows, records, analysis.qc_shots)
    ]
    return csv_text(SHOT_COLUMNS + QC_COLUMNS + ["qc_terms"], rows)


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
        "video": {
            "frame_width_px": source.info.frame_width,
            "frame_height_px": source.info.frame_height,
            "fps": source.info.fps,
            "frame_count": analysis.frame_count,
            "codec": source.info.codec,
            "start_timecode": analysis.clock.timecode(0),
            "timecode_from_file": source.info.timecode is not None,
        },
        "layout": {
            "name": source.layout.name,
            "description": source.layout.description,
            "how": source.layout_reason,
            "swap_eyes": source.swap_eyes,
            "eye_width_px": source.eye_width_px,
            "eye_height_px": source.eye_height_px,
        }
        | source.format_details(),
        "warnings": list(source.warnings) + analysis.warnings,  # the reader's, then the analysis's (cut list)
        "display": asdict(analysis.display) | {"divergence_pct": analysis.display.divergence_pct},
        "budget": {k: clean(v) for k, v in asdict(analysis.limits).items()},
        "matcher": {
            "name": settings.matcher,
            "matching_width_px": settings.matching_width_px,
            "search_min_px": analysis.search_range_px.min_px,
            "search_max_px": analysis.search_range_px.max_px,
        },
        "analysis_fps": settings.analysis_fps,
        "settings": analysis.settings_record,
        "analysed_frames": len(analysis.frames),
        "held_frames": int(analysis.frames.held().sum()),
        "decode_errors": analysis.decode_errors,
        "missing_frames": [list(r) for r in analysis.missing_frames],
        "verdict": worst_verdict(verdicts),
        "counts": {v: verdicts.count(v) for v in VERDICTS},
        "shots": [{k: clean(v) for k, v in asdict(s).items()} for s in analysis.shots],
        "as_shown_after_disparity_adjustment": _as_shown(analysis),
        "latitude": _latitude_summary(analysis),
        "qc": {
            "limits": asdict(settings.qc_limits),
            "eye_height_px": source.eye_height_px,
            "shots": [{k: clean(v) for k, v in asdict(q).items()} for q in analysis.qc_shots],
        }
        if settings.qc
        else None,
        "versions": {
            "comfortkit": package_version(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "opencv": cv2.__version__,
            "av": av.__version__,
        },
    }


def _as_shown(analysis: Analysis) -> list[dict] | None:
    """Per shot, spatial video's p1/p99 after the file's horizontal disparity adjustment (None without one)."""
    from comfortkit.io.mvhevc import MvhevcSource

    source = analysis.source
    if not isinstance(source, MvhevcSource) or source.spatial.horizontal_disparity_adjustment_pct is None:
        return None
    rows = []
    for shot in analysis.shots:
        p1, p99 = (float(v) for v in source.spatial.shown_disparity_pct([shot.disp_p1_pct, shot.disp_p99_pct]))
        values = {
            "disp_p1_pct": p1,
            "disp_p99_pct": p99,
            "angle_p1_deg": float(analysis.display.parallax_angle_deg(p1)),
            "angle_p99_deg": float(analysis.display.parallax_angle_deg(p99)),
        }
        rows.append(
            {"shot": shot.shot, "adjustment_pct": source.spatial.horizontal_disparity_adjustment_pct}
            | {k: v if math.isfinite(v) else None for k, v in values.items()}
        )
    return rows


def write_tables(analysis: Analysis, out_dir: Path) -> list[Path]:
    """frames.csv and shots.csv."""
    paths = [out_dir / "frames.csv", out_dir / "shots.csv"]
    write_text_atomic(paths[0], frames_csv(analysis))
    write_text_atomic(paths[1], shots_csv(analysis))
    return paths


def write_summary(analysis: Analysis, out_dir: Path) -> Path:
    """summary.json; written after every other output, so its presence marks a finished run."""
    path = out_dir / "summary.json"
    write_text_atomic(path, json.dumps(summary(analysis), indent=2, default=_json_default) + "\n")
    return path


def _json_default(value: object) -> int | float | str:
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(type(value))
