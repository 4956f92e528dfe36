"""Report pictures: the whole-video depth script, a contact sheet of every shot and shot sheets.

The depth script and shot sheets are drawn with matplotlib (Agg); the contact sheet is composed
from the cached thumbnails with OpenCV, so it costs about a millisecond a shot.

Colours: red = in front of the screen (d > 0), blue = behind (d < 0), as in depth scripts.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import TwoSlopeNorm  # noqa: E402

from comfortkit.comfort.histograms import HISTOGRAM_EDGES_PCT  # noqa: E402
from comfortkit.comfort.scoring import ShotScore  # noqa: E402
from comfortkit.pipeline import Analysis  # noqa: E402
from comfortkit.report import SHEETS  # noqa: E402
from comfortkit.report.qc_plots import draw_qc_panel, draw_qc_strip, sheet_figure  # noqa: E402
from comfortkit.writing import atomic_path, remove_stale_temporaries  # noqa: E402

FRONT_COLOUR, BEHIND_COLOUR = "#d62728", "#1f77b4"
VERDICT_COLOURS = {"ok": "#2ca02c", "warn": "#ff7f0e", "fail": "#d62728"}
MAX_LABELLED_SHOTS = 40
"""The depth script names its shots only up to this many (beyond, the labels would overlap)."""
SHEET_AXES = (
    (0.045, 0.12, 0.26, 0.62),
    (0.35, 0.12, 0.27, 0.62),
    (0.625, 0.12, 0.008, 0.62),
    (0.755, 0.12, 0.235, 0.62),
)
"""Shot-sheet boxes (figure fractions): histogram, worst frame, its colour bar, angle over time. Fixed
rather than constrained layout, which took a third of a sheet's time."""
CONTACT_COLUMNS, CONTACT_ROWS = 8, 12
"""Thumbnails per row and rows per contact-sheet page (96 shots a page)."""
CONTACT_CAPTION_PX = 22
"""Height of the verdict-coloured caption strip above each contact-sheet thumbnail."""
SHEETS_PER_WORKER = 6
"""Shot sheets are drawn in a process pool, one worker per this many sheets up to one per core: a worker's
start-up (importing matplotlib, receiving the analysis) costs about as much as 2 sheets."""


def draw_depth_band(ax, time_s, p1_pct, p50_pct, p99_pct, end_s: float) -> None:
    """The p1–p99 band (red part in front, blue part behind) and the median, as steps: each
    analysed value holds until the next one, the last one to ``end_s``."""
    t = np.append(time_s, end_s)
    p1, p50, p99 = (np.append(v, v[-1:]) for v in (np.asarray(p1_pct), np.asarray(p50_pct), np.asarray(p99_pct)))
    ax.fill_between(
        t, np.maximum(p1, 0), np.maximum(p99, 0), color=FRONT_COLOUR, alpha=0.35, step="post", label="p1–p99 in front"
    )
    ax.fill_between(
        t, np.minimum(p1, 0), np.minimum(p99, 0), color=BEHIND_COLOUR, alpha=0.35, step="post", label="p1–p99 behind"
    )
    ax.step(t, p50, where="post", color="black", linewidth=1, label="median (p50)")


def _budget_lines(ax, analysis: Analysis, horizontal: bool = True) -> None:
    """Budget limits and divergence as lines at their %W values."""
    limits = analysis.limits
    line = ax.axhline if horizontal else ax.axvline
    line(0.0, color="black", linewidth=0.8)
    if math.isfinite(limits.front_max_pct):
        line(
            limits.front_max_pct,
            color=FRONT_COLOUR,
            linestyle="--",
            linewidth=1,
            label=f"{limits.rule} front {limits.front_max_pct:.2f} %W",
        )
    if math.isfinite(limits.behind_max_pct):
        line(
            -limits.behind_max_pct,
            color=BEHIND_COLOUR,
            linestyle="--",
            linewidth=1,
            label=f"{limits.rule} behind {limits.behind_max_pct:.2f} %W",
        )
    line(
        -analysis.display.divergence_pct,
        color="purple",
        linestyle=":",
        linewidth=1,
        label=f"divergence {analysis.display.divergence_pct:.2f} %W",
    )


def _save(figure, path: Path) -> Path:
    with atomic_path(path) as temporary:
        figure.savefig(
            temporary, dpi=110, format="png", pil_kwargs={"compress_level": 1}
        )  # 3x faster than level 6, ~15 % larger
    plt.close(figure)
    return path


def depth_script(analysis: Analysis, path: Path) -> Path:
    """p1-p99 band over time (red in front, blue behind), p50, budget lines, cuts, shot verdicts."""
    table = analysis.frames
    fps = analysis.source.info.fps
    end_s = analysis.frame_count / fps
    figure, ax = plt.subplots(figsize=(12, 4.5), layout="constrained")
    draw_depth_band(ax, table.time_s, table.disp_p1_pct, table.disp_p50_pct, table.disp_p99_pct, end_s)
    for n, (first, last) in enumerate(analysis.missing_frames):
        ax.axvspan(
            first / fps, (last + 1) / fps, color="gray", alpha=0.3, hatch="//", label=None if n else "not decodable"
        )
    _budget_lines(ax, analysis)
    shots = analysis.shots
    ax.vlines(
        [s.start_frame / fps for s in shots[1:]], 0, 1, transform=ax.get_xaxis_transform(), color="gray", linewidth=0.8
    )
    for verdict, colour in VERDICT_COLOURS.items():  # one collection per verdict: fast for thousands of shots
        spans = [(s.start_s, s.end_s - s.start_s) for s in shots if s.verdict == verdict]
        if spans:
            ax.broken_barh(spans, (0.97, 0.03), transform=ax.get_xaxis_transform(), color=colour)
    if len(shots) <= MAX_LABELLED_SHOTS:
        top = ax.get_ylim()[1]
        for shot in shots:
            ax.text((shot.start_s + shot.end_s) / 2, top, f"shot {shot.shot}", ha="center", va="top", fontsize=7)
    ax.set_xlim(0, end_s)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("disparity (%W)   + in front / − behind")
    ax.set_title(
        f"Depth script (strips: shot verdict, then QC verdict, ok/warn/fail): {analysis.source.info.path.name} "
        f"on {analysis.display.describe()} — budget {analysis.limits.rule}"
    )
    ax.legend(loc="lower left", fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    draw_qc_strip(ax, analysis)
    return _save(figure, path)


def shot_sheet(analysis: Analysis, shot: ShotScore, path: Path) -> Path:
    """Histogram against the budget, the worst frame with a signed disparity map, parallax over time."""
    figure, (hist_ax, image_ax, colour_ax, time_ax), qc_cell = sheet_figure(analysis, SHEET_AXES)
    frames = analysis.frames.rows(shot.start_frame, shot.end_frame)
    centres = (HISTOGRAM_EDGES_PCT[:-1] + HISTOGRAM_EDGES_PCT[1:]) / 2
    if len(frames):
        counts = frames.histograms.summed().astype(np.float64)
        # Pool the 0.02 %W bins into 0.1 %W bars for readability.
        coarse = counts.reshape(-1, 5).sum(axis=1)
        x = centres.reshape(-1, 5).mean(axis=1)
        shown = (
            (x > shot.disp_p1_pct - 1.5) & (x < shot.disp_p99_pct + 1.5)
            if math.isfinite(shot.disp_p1_pct)
            else coarse > 0
        )
        share = coarse / max(1.0, coarse.sum()) * 100
        hist_ax.bar(x[shown], share[shown], width=0.1, color=np.where(x[shown] > 0, FRONT_COLOUR, BEHIND_COLOUR))
    _budget_lines(hist_ax, analysis, horizontal=False)
    if math.isfinite(shot.disp_p1_pct):
        limits = analysis.limits
        near_limits = [v for v in (limits.front_max_pct, -limits.behind_max_pct) if math.isfinite(v)]
        hist_ax.set_xlim(min([shot.disp_p1_pct, *near_limits]) - 1.0, max([shot.disp_p99_pct, *near_limits]) + 1.0)
    for value, name in ((shot.disp_p1_pct, "p1"), (shot.disp_p99_pct, "p99")):
        if math.isfinite(value):
            hist_ax.axvline(value, color="black", linestyle="-.", linewidth=0.8)
            hist_ax.text(value, hist_ax.get_ylim()[1] * 0.95, name, fontsize=7, ha="center")
    hist_ax.set_xlabel("disparity (%W)   + in front / − behind")
    hist_ax.set_ylabel("pixels (%)")
    hist_ax.set_title(f"Shot {shot.shot}: {shot.verdict.upper()}", color=VERDICT_COLOURS[shot.verdict])
    hist_ax.legend(fontsize=6, loc="upper left")

    preview = analysis.cache.load_preview(shot.worst_frame)
    if preview is not None:
        thumbnail, disparity = preview
        image_ax.imshow(thumbnail)
        finite = np.abs(disparity[np.isfinite(disparity)])
        limit = max(0.5, float(np.percentile(finite, 99))) if finite.size else 1.0  # robust colour range
        overlay = image_ax.imshow(
            np.ma.masked_invalid(disparity), cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -limit, limit), alpha=0.6
        )
        figure.colorbar(overlay, cax=colour_ax, label="disparity (%W)")
    else:
        colour_ax.axis("off")
    image_ax.set_title(f"worst frame {shot.worst_frame} (red in front, blue behind)", fontsize=9)
    image_ax.axis("off")

    if len(frames):
        display = analysis.display
        time_ax.plot(frames.time_s, frames.angle_p99_deg, color=FRONT_COLOUR, marker=".", label="p99 angle")
        time_ax.plot(frames.time_s, frames.angle_p1_deg, color=BEHIND_COLOUR, marker=".", label="p1 angle")
        limits = analysis.limits
        for pct, colour in ((limits.front_max_pct, FRONT_COLOUR), (-limits.behind_max_pct, BEHIND_COLOUR)):
            if math.isfinite(pct):
                time_ax.axhline(float(display.parallax_angle_deg(pct)), color=colour, linestyle="--", linewidth=1)
        time_ax.axhline(0, color="black", linewidth=0.8)
    time_ax.set_xlabel("time (s)")
    time_ax.set_ylabel("parallax angle (deg)")
    time_ax.set_title(f"frames {shot.start_frame}–{shot.end_frame} ({shot.start_s:.2f}–{shot.end_s:.2f} s)", fontsize=9)
    time_ax.legend(fontsize=7)
    time_ax.grid(alpha=0.3)
    reasons = "\n".join(shot.reasons) if shot.reasons else "within budget"
    figure.suptitle(reasons, fontsize=7, x=0.01, y=0.99, ha="left", va="top")
    if qc_cell is not None:
        draw_qc_panel(figure, qc_cell, analysis, shot)
    return _save(figure, path)


def _contact_tile(analysis: Analysis, shot: ShotScore, width: int, height: int) -> np.ndarray:
    """The shot's worst frame (RGB) under a verdict-coloured strip with its number, verdict and p1..p99."""
    import cv2

    caption_px = CONTACT_CAPTION_PX
    tile = np.full((height + caption_px, width, 3), 255, dtype=np.uint8)
    preview = analysis.cache.load_preview(shot.worst_frame)
    if preview is not None:
        tile[caption_px:] = cv2.resize(preview[0], (width, height), interpolation=cv2.INTER_AREA)
    colour = tuple(int(VERDICT_COLOURS[shot.verdict][i : i + 2], 16) for i in (1, 3, 5))
    tile[:caption_px] = colour
    extremes = f" {shot.disp_p1_pct:+.1f}..{shot.disp_p99_pct:+.1f}%W" if math.isfinite(shot.disp_p1_pct) else ""
    cv2.putText(
        tile,
        f"{shot.shot} {shot.verdict.upper()}{extremes}",
        (4, caption_px - 6),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.45,
        (255, 255, 255),
        1,
        cv2.LINE_AA,
    )
    return tile


def contact_sheets(
    analysis: Analysis, report_dir: Path, columns: int = CONTACT_COLUMNS, rows: int = CONTACT_ROWS
) -> list[Path]:
    """Every shot's worst frame as a thumbnail with shot number, verdict colour and p1..p99 (%W), in
    pages of ``columns`` x ``rows``: contact_sheet.png, then contact_sheet_2.png, ..."""
    import cv2

    from comfortkit.pipeline import PREVIEW_WIDTH_PX

    width = PREVIEW_WIDTH_PX
    height = max(2, int(round(width * analysis.source.eye_height_px / analysis.source.eye_width_px)))
    per_page = columns * rows
    gap = 4
    paths = []
    tile_h, tile_w = height + CONTACT_CAPTION_PX, width
    for page, first in enumerate(range(0, max(1, len(analysis.shots)), per_page), start=1):
        shots = analysis.shots[first : first + per_page]
        across = min(columns, max(1, len(shots)))
        down = max(1, math.ceil(len(shots) / across))
        sheet = np.full((down * (tile_h + gap) + gap, across * (tile_w + gap) + gap, 3), 255, dtype=np.uint8)
        for n, shot in enumerate(shots):  # each tile drawn straight into the page: one page in memory at a time
            y, x = gap + (n // across) * (tile_h + gap), gap + (n % across) * (tile_w + gap)
            sheet[y : y + tile_h, x : x + tile_w] = _contact_tile(analysis, shot, width, height)
        path = report_dir / ("contact_sheet.png" if page == 1 else f"contact_sheet_{page}.png")
        with atomic_path(path) as temporary:
            ok, data = cv2.imencode(".png", cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR, dst=sheet))  # in place
            Path(temporary).write_bytes(data)
        paths.append(path)
    return paths


def sheet_shots(analysis: Analysis, sheets: str) -> list[ShotScore]:
    """The shots that get a full sheet under ``--sheets`` (flagged = warn or fail)."""
    if sheets not in SHEETS:
        raise ValueError(f"sheets must be one of {SHEETS}, not {sheets!r}")
    if sheets == "none":
        return []
    return [s for s in analysis.shots if sheets == "all" or s.verdict != "ok"]


def write_plots(analysis: Analysis, report_dir: Path, sheets: str = "flagged", on_shot=None) -> list[Path]:
    """depth_script.png, the contact sheet(s) and the shot sheets ``sheets`` selects; ``on_shot()`` after each sheet."""
    report_dir.mkdir(parents=True, exist_ok=True)
    paths = [depth_script(analysis, report_dir / "depth_script.png"), *contact_sheets(analysis, report_dir)]
    jobs = [(shot, report_dir / f"shot_{shot.shot:03d}.png") for shot in sheet_shots(analysis, sheets)]
    workers = min(os.cpu_count() or 1, len(jobs) // SHEETS_PER_WORKER)
    if workers < 2:
        for shot, path in jobs:
            paths.append(shot_sheet(analysis, shot, path))
            if on_shot:
                on_shot()
    else:
        paths += _sheets_in_pool(analysis, jobs, workers, on_shot)
    for stale in set(report_dir.glob("shot_[0-9][0-9][0-9].png")) - set(paths):
        stale.unlink(missing_ok=True)
        remove_stale_temporaries(stale)
    return paths


_POOL_ANALYSIS: Analysis | None = None
"""The analysis a sheet-drawing worker process received once, at its start."""


def _receive_analysis(analysis: Analysis) -> None:
    global _POOL_ANALYSIS
    _POOL_ANALYSIS = analysis


def _sheet_of_received(shot: ShotScore, path: Path) -> Path:
    return shot_sheet(_POOL_ANALYSIS, shot, path)


def _sheets_in_pool(analysis: Analysis, jobs: list[tuple[ShotScore, Path]], workers: int, on_shot) -> list[Path]:
    """The shot sheets of ``jobs`` drawn by ``workers`` processes, in the order of ``jobs``; ``on_shot()`` as each
    is written."""
    from comfortkit.interrupts import as_completed, deferred
    from comfortkit.pools import process_pool

    with process_pool(workers, initializer=_receive_analysis, initargs=(analysis,)) as pool:
        with deferred():
            futures = [pool.submit(_sheet_of_received, shot, path) for shot, path in jobs]
        for future in as_completed(futures):
            future.result()
            if on_shot:
                on_shot()
    return [future.result() for future in futures]
