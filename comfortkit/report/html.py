"""report/index.html: one self-contained page (inline script, styles and data; thumbnails beside it in report/thumbs/).

The page is drawn in the browser from the same records as frames.csv and shots.csv (report/tables.py),
with SVG written by the page's own vanilla JS (report.html): no library, no network, works from
file://, one SVG path per series so it stays fast for thousands of shots.
"""

from __future__ import annotations

import functools
import json
import math
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from comfortkit.analysis.result import Analysis
from comfortkit.comfort import BudgetLimits
from comfortkit.comfort.histograms import BAR_EDGES_PCT, BAR_MARGIN_PCT, Histograms, bar_shares_pct
from comfortkit.comfort.scoring import VERDICTS
from comfortkit.report.tables import frame_columns, shot_records
from comfortkit.runtime.writing import atomic_path, write_text_atomic

if TYPE_CHECKING:  # scipy's solver is imported only where a plan is made; matplotlib only where colours are drawn
    from matplotlib.colors import Colormap

    from comfortkit.repositioning.zdp import Trajectory

JPEG_QUALITY = 82
OVERLAY_ALPHA = 0.6
"""Weight of the disparity colour over the worst frame's left view."""


def _clean(value: object) -> object:
    """JSON-ready: numpy scalars to Python, non-finite floats to null, tuples to lists."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    return value


def _histogram(histograms: Histograms, shot: dict) -> dict | None:
    """The shot's pooled histogram (``histograms``: its analysed frames') as shares (%) of 0.1 %W bars around its
    p1..p99.
    """
    if not len(histograms) or not math.isfinite(shot["disp_p1_pct"]):
        return None
    left = BAR_EDGES_PCT[:-1]
    shown = np.flatnonzero(
        (left > shot["disp_p1_pct"] - BAR_MARGIN_PCT) & (left < shot["disp_p99_pct"] + BAR_MARGIN_PCT)
    )
    share = bar_shares_pct(histograms.summed())
    step = float(BAR_EDGES_PCT[1] - BAR_EDGES_PCT[0])
    return {
        "start_pct": round(float(left[shown[0]]), 4),
        "step_pct": step,
        "share_pct": [round(float(v), 3) for v in share[shown[0] : shown[-1] + 1]],
    }


def _disparity_overlay(thumbnail_rgb: np.ndarray, disparity_pct: np.ndarray) -> tuple[np.ndarray, float]:
    """The left view with its signed disparity over it (RdBu_r: red in front, blue behind), and the colour scale
    (±%W).
    """
    finite = np.abs(disparity_pct[np.isfinite(disparity_pct)])
    limit = max(0.5, float(np.percentile(finite, 99))) if finite.size else 1.0  # robust colour range
    colours = _disparity_colours()(np.clip(np.nan_to_num(disparity_pct) / limit * 0.5 + 0.5, 0, 1))[..., :3] * 255
    valid = np.isfinite(disparity_pct)[..., None]
    grey = np.repeat(cv2.cvtColor(thumbnail_rgb, cv2.COLOR_RGB2GRAY)[..., None], 3, axis=2).astype(np.float64)
    blended = np.where(valid, OVERLAY_ALPHA * colours + (1 - OVERLAY_ALPHA) * grey, grey)
    return np.clip(blended, 0, 255).astype(np.uint8), limit


@functools.cache
def _disparity_colours() -> Colormap:
    """RdBu_r, made once: matplotlib's registry hands out a fresh copy, whose colour table is built anew, each time."""
    from matplotlib import colormaps

    return colormaps["RdBu_r"]


def _write_jpeg(path: Path, rgb: np.ndarray) -> None:
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    with atomic_path(path) as temporary:
        temporary.write_bytes(data.tobytes())


def _shot_images(analysis: Analysis, shot: dict, report_dir: Path) -> tuple[dict, list[Path]]:
    """thumbs/shot_NNN.jpg (worst frame's left view) and thumbs/shot_NNN_disparity.jpg, from the cached previews."""
    preview = analysis.cache.load_preview(shot["worst_frame"])
    if preview is None:
        return {}, []
    thumbnail, disparity = preview
    overlay, limit = _disparity_overlay(thumbnail, disparity)
    names = [f"thumbs/shot_{shot['shot']:03d}.jpg", f"thumbs/shot_{shot['shot']:03d}_disparity.jpg"]
    _write_jpeg(report_dir / names[0], thumbnail)
    _write_jpeg(report_dir / names[1], overlay)
    return {"thumb": names[0], "worst_image": names[1], "worst_scale_pct": limit}, [report_dir / n for n in names]


def _meta(analysis: Analysis, title: str) -> dict:
    source, limits, display = analysis.source, analysis.limits, analysis.display
    verdicts = [s.verdict for s in analysis.shots]
    budget = (
        [f"{limits.rule}:"]
        + [
            f"{name} {value:.2f} %W"
            for name, value in (
                ("front", limits.front_max_pct),
                ("behind", limits.behind_max_pct),
                ("total", limits.total_max_pct),
            )
            if math.isfinite(value)
        ]
        + [f"divergence at {display.divergence_pct:.2f} %W behind"]
    )
    deg = lambda pct: float(display.parallax_angle_deg(pct)) if math.isfinite(pct) else None  # noqa: E731
    notes = list(analysis.decode_errors) + [f"frames {a}–{b} could not be decoded" for a, b in analysis.missing_frames]
    search = analysis.search_range_px
    return {
        "title": title,
        "input": str(source.info.path),
        "input_name": source.info.path.name,
        "right": str(source.right_info.path) if source.right_info else None,
        "video": source.info.description,
        "fps": source.info.fps,
        "frame_count": analysis.frame_count,
        "start_timecode": analysis.clock.timecode(0),
        "timecode_from_file": source.info.timecode is not None,
        "layout": f"{source.layout.name} ({source.layout.description}){', eyes swapped' if source.swap_eyes else ''}, "
        f"eye {source.eye_width_px}x{source.eye_height_px} px",
        "layout_how": source.layout_reason,
        "display": display.describe(),
        "budget_text": " ".join(budget),
        "budget": {"front_max_pct": limits.front_max_pct, "behind_max_pct": limits.behind_max_pct},
        "front_max_deg": deg(limits.front_max_pct),
        "behind_max_deg": (
            -float(display.parallax_angle_deg(-limits.behind_max_pct)) if math.isfinite(limits.behind_max_pct) else None
        ),
        "divergence_pct": display.divergence_pct,
        "matcher": f"{analysis.settings.matcher} at {analysis.settings.matching_width_px} px, "
        f"search {search.min_px:+.0f}…{search.max_px:+.0f} px, "
        f"{analysis.settings.analysis_fps:g} analysed frames/s ({len(analysis.frames)} frames)",
        "notes": notes,
        "counts": {v: verdicts.count(v) for v in VERDICTS},
    }


def _reposition_data(
    analysis: Analysis, plan: Trajectory, limits: BudgetLimits, title: str
) -> tuple[dict, dict[int, dict]]:
    """Per analysed frame Δ and the percentiles after it; per shot the rows of report/zdp_shots.csv."""
    from comfortkit.report.zdp_files import shot_rows

    pct = 100.0 / plan.eye_width_px
    frames = np.asarray(plan.sample_frame)
    angle = analysis.display.parallax_angle_deg
    shot_frames: dict[int, list[int]] = {}
    for i, shot in enumerate(plan.sample_shot):
        shot_frames.setdefault(int(shot), []).append(i)
    data = {
        "title": title,
        "shot_frames": shot_frames,
        "frames": {
            "frame": frames,
            "time_s": frames / plan.fps,
            "shift_pct": plan.shift_px[frames] * pct,
            "disp_p1_pct_after": plan.lo_after_px * pct,
            "disp_p50_pct_after": plan.median_after_px * pct,
            "disp_p99_pct_after": plan.hi_after_px * pct,
            "angle_p1_deg_after": angle(plan.lo_after_px * pct),
            "angle_p99_deg_after": angle(plan.hi_after_px * pct),
        },
    }
    return data, {row["shot"]: row for row in shot_rows(plan, limits)}


def report_page(data: dict) -> str:
    """The page with ``data`` inlined as JSON (``</`` escaped so no string can close the script)."""
    template = resources.files("comfortkit.report").joinpath("report.html").read_text(encoding="utf-8")
    payload = json.dumps(_clean(data), separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    return template.replace("/*REPORT_DATA*/", payload, 1)


def write_html_report(
    analysis: Analysis,
    report_dir: Path,
    title: str | None = None,
    plan: Trajectory | None = None,
    plan_limits: BudgetLimits | None = None,
    cues: list[dict] | None = None,
) -> list[Path]:
    """report_dir/index.html and its thumbnails. With a reposition ``plan`` (and the recipe's limits),
    the shift over time and the before/after percentiles are added; with ``cues`` (cues.csv's rows) a subtitle
    lane on the depth script."""
    title = (
        title or f"{analysis.source.info.path.name} on {analysis.display.describe()} — budget {analysis.limits.rule}"
    )
    written: list[Path] = []
    shots = shot_records(analysis)
    for shot in shots:
        images, paths = _shot_images(analysis, shot, report_dir)
        histograms = analysis.frames.rows(shot["start_frame"], shot["end_frame"]).histograms
        shot |= images | {
            "histogram": _histogram(histograms, shot),
            "worst_timecode": analysis.clock.timecode(shot["worst_frame"]),
        }
        written += paths
    frames: dict[str, Any] = frame_columns(analysis)  # lists, and an array added: all JSON once _clean'd
    frames["angle_p50_deg"] = analysis.display.parallax_angle_deg(np.asarray(frames["disp_p50_pct"], dtype=np.float64))
    data = {"meta": _meta(analysis, title), "frames": frames, "shots": shots, "reposition": None, "subtitles": cues}
    if plan is not None:
        if plan_limits is None:
            raise ValueError("write_html_report: a plan needs plan_limits, the limits it was planned for")
        data["reposition"], rows = _reposition_data(analysis, plan, plan_limits, title)
        for shot in shots:
            shot |= {k: v for k, v in rows.get(shot["shot"], {}).items() if k not in shot}
    page = report_dir / "index.html"
    write_text_atomic(page, report_page(data))
    return [page, *written]
