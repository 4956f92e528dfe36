"""Report pictures: the whole-video depth script, a contact sheet of every shot and the shot sheets
(report/shot_sheet.py) of the shots ``--sheets`` picks.

The depth script is drawn with matplotlib (Agg), the shot sheets too, in a process pool for many;
the contact sheet is composed from the cached thumbnails with OpenCV, about a millisecond a shot.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt

from comfortkit.analysis.result import Analysis
from comfortkit.comfort.scoring import ShotScore
from comfortkit.report import SHEETS
from comfortkit.report.figures import (
    BEHIND_COLOUR,
    DPI,
    FRONT_COLOUR,
    VERDICT_COLOURS,
    budget_lines,
    png_bytes,
    save_png,
)
from comfortkit.report.qc_plots import draw_qc_strip
from comfortkit.report.shot_sheet import ShotSheet
from comfortkit.runtime.writing import atomic_path, remove_stale_temporaries

if TYPE_CHECKING:
    from matplotlib.axes import Axes

DEPTH_SCRIPT_MARGINS = {"left": 0.047, "right": 0.99, "top": 0.905, "bottom": 0.2}
"""The depth script's plot within its 12 x 4.5 in figure (fractions): room for the two-line title, the axis labels
and the legend under the plot. Fixed, as matplotlib's constrained layout cost a third of the picture's time."""
SHOT_LABEL_PT = 7
"""Size of the depth script's shot labels."""
SHOT_LABEL_GAP_PX = 8
"""Least room between two shot labels of the depth script; shots whose label would come closer go unnamed."""
CONTACT_COLUMNS, CONTACT_ROWS = 8, 12
"""Thumbnails per row and rows per contact-sheet page (96 shots a page)."""
CONTACT_CAPTION_PX = 22
"""Height of the verdict-coloured caption strip above each contact-sheet thumbnail."""
SHEETS_PER_WORKER = 8
"""Shot sheets are drawn in a process pool, one worker per this many sheets up to one per core: a worker's start-up
(forking, receiving the analysis, drawing its sheet figure's fixed part) costs about 1.2 s once the forkserver has
imported matplotlib (`comfort analyze` warms it while the film is analysed; 3.4 s cold), a sheet 75-95 ms in one
process (2-core x86_64): a pool of two pays from about 16 sheets."""


def held_steps(
    time_s: npt.ArrayLike, values: list[npt.ArrayLike], cuts_s: npt.ArrayLike, end_s: float
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Each analysed value held from its time until the next analysed frame, but never across a cut: a shot's
    first value from the shot's start, its last one to the shot's end (``cuts_s``: the times shots start, after
    the first; ``end_s``: the video's end). Returns x and each of ``values`` as a polyline of flat segments,
    NaN-broken over shots without an analysed frame."""
    t = np.asarray(time_s, dtype=np.float64)
    edges = np.r_[0.0, np.asarray(cuts_s, dtype=np.float64), end_s]
    shot = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(edges) - 2)
    first = np.r_[True, shot[1:] != shot[:-1]]
    last = np.r_[shot[1:] != shot[:-1], True]
    starts = np.where(first, edges[shot], t)
    ends = np.where(last, edges[shot + 1], np.r_[t[1:], end_s])
    gap = np.r_[starts[1:] > ends[:-1], False]  # a shot with no analysed frame lies between
    pieces = lambda a, b: np.column_stack([a, b, np.where(gap, np.nan, b)]).ravel()  # noqa: E731
    return pieces(starts, ends), [pieces(v, v) for v in (np.asarray(v, dtype=np.float64) for v in values)]


def draw_depth_band(
    ax: Axes,
    time_s: npt.ArrayLike,
    p1_pct: npt.ArrayLike,
    p50_pct: npt.ArrayLike,
    p99_pct: npt.ArrayLike,
    cuts_s: npt.ArrayLike,
    end_s: float,
) -> None:
    """The p1–p99 band (red part in front, blue part behind) and the median, each analysed value held until the
    next one and never across a cut (held_steps)."""
    t, (p1, p50, p99) = held_steps(time_s, [p1_pct, p50_pct, p99_pct], cuts_s, end_s)
    ax.fill_between(t, np.fmax(p1, 0), np.fmax(p99, 0), color=FRONT_COLOUR, alpha=0.35, label="p1–p99 in front")
    ax.fill_between(t, np.fmin(p1, 0), np.fmin(p99, 0), color=BEHIND_COLOUR, alpha=0.35, label="p1–p99 behind")
    ax.plot(t, p50, color="black", linewidth=1, label="median (p50)")


def depth_script(analysis: Analysis, path: Path) -> Path:
    """p1-p99 band over time (red in front, blue behind), p50, budget lines, cuts, shot verdicts."""
    table = analysis.frames
    fps = analysis.source.info.fps
    end_s = analysis.frame_count / fps
    figure, ax = plt.subplots(figsize=(12, 4.5), dpi=DPI)
    figure.subplots_adjust(**DEPTH_SCRIPT_MARGINS)
    cuts_s = [s.start_frame / fps for s in analysis.shots[1:]]
    draw_depth_band(ax, table.time_s, table.disp_p1_pct, table.disp_p50_pct, table.disp_p99_pct, cuts_s, end_s)
    for n, (first, last) in enumerate(analysis.missing_frames):
        ax.axvspan(
            first / fps, (last + 1) / fps, color="gray", alpha=0.3, hatch="//", label=None if n else "not decodable"
        )
    budget_lines(ax, analysis)
    shots = analysis.shots
    ax.vlines(cuts_s, 0, 1, transform=ax.get_xaxis_transform(), color="gray", linewidth=0.8)
    for verdict, colour in VERDICT_COLOURS.items():  # one collection per verdict: fast for thousands of shots
        spans = [(s.start_s, s.end_s - s.start_s) for s in shots if s.verdict == verdict]
        if spans:
            ax.broken_barh(spans, (0.97, 0.03), transform=ax.get_xaxis_transform(), color=colour)
    ax.set_xlim(0, end_s)
    name_shots(ax, shots, figure.dpi)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("disparity (%W)   + in front / − behind")
    ax.set_title(  # two lines: one ran past the figure's edges with a long file name and display
        f"Depth script: {analysis.source.info.path.name} on {analysis.display.describe()} — budget "
        f"{analysis.limits.rule}\n(strips at the top: shot verdict, then QC verdict; ok/warn/fail)",
        fontsize=10,
    )
    figure.legend(loc="lower center", fontsize=7, ncol=5, frameon=False)  # under the plot: never over a line
    ax.grid(alpha=0.3)
    draw_qc_strip(ax, analysis)
    save_png(figure, path)
    plt.close(figure)
    return path


def name_shots(ax: Axes, shots: list[ShotScore], dpi: float) -> None:
    """Each shot's number at the top of the plot, centred on it ("shot N" where every shot has room for that),
    leaving out those that would come within SHOT_LABEL_GAP_PX of the label before (widths from the font's average
    character, 0.6 em)."""
    top = ax.get_ylim()[1]
    to_px = lambda times_s: ax.transData.transform([(t, top) for t in times_s])[:, 0]  # noqa: E731
    starts_px, ends_px = to_px([s.start_s for s in shots]), to_px([s.end_s for s in shots])
    char_px = 0.6 * SHOT_LABEL_PT * dpi / 72
    named = (ends_px - starts_px).min() >= char_px * (len(f"shot {shots[-1].shot}") + 1)
    free_from_px = -math.inf
    for shot, centre_px in zip(shots, (starts_px + ends_px) / 2):
        label = f"shot {shot.shot}" if named else str(shot.shot)
        half_px = char_px * len(label) / 2
        if centre_px - half_px >= free_from_px:
            ax.text((shot.start_s + shot.end_s) / 2, top, label, ha="center", va="top", fontsize=SHOT_LABEL_PT)
            free_from_px = centre_px + half_px + SHOT_LABEL_GAP_PX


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

    from comfortkit.analysis.result import PREVIEW_WIDTH_PX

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
            Path(temporary).write_bytes(png_bytes(cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR, dst=sheet)))  # in place
        paths.append(path)
    return paths


def sheet_shots(analysis: Analysis, sheets: str) -> list[ShotScore]:
    """The shots that get a full sheet under ``--sheets`` (flagged = warn or fail)."""
    if sheets not in SHEETS:
        raise ValueError(f"sheets must be one of {SHEETS}, not {sheets!r}")
    if sheets == "none":
        return []
    return [s for s in analysis.shots if sheets == "all" or s.verdict != "ok"]


def write_plots(
    analysis: Analysis,
    report_dir: Path,
    sheets: str = "flagged",
    on_shot: Callable[[], None] | None = None,
    meanwhile: Callable[[], list[Path]] | None = None,
) -> list[Path]:
    """depth_script.png, the contact sheet(s) and the shot sheets ``sheets`` selects; ``on_shot()`` after each sheet.
    Many sheets are drawn by a pool of processes, started first, while this one draws the rest and writes what
    ``meanwhile()`` writes (other report files, whose paths come back too)."""
    report_dir.mkdir(parents=True, exist_ok=True)
    jobs = [(shot, report_dir / f"shot_{shot.shot:03d}.png") for shot in sheet_shots(analysis, sheets)]
    workers = min(os.cpu_count() or 1, len(jobs) // SHEETS_PER_WORKER)
    with contextlib.ExitStack() as stack:
        pooled = _sheets_in_pool(stack, analysis, jobs, workers) if workers >= 2 else None
        paths = [depth_script(analysis, report_dir / "depth_script.png"), *contact_sheets(analysis, report_dir)]
        if meanwhile:
            paths += meanwhile()
        if pooled is None:
            sheet = ShotSheet(analysis)
            for shot, path in jobs:
                paths.append(sheet.write(shot, path))
                if on_shot:
                    on_shot()
            sheet.close()
        else:
            paths += _finished(pooled, on_shot)
    for stale in set(report_dir.glob("shot_[0-9][0-9][0-9].png")) - set(paths):
        stale.unlink(missing_ok=True)
        remove_stale_temporaries(stale)
    return paths


_POOL_SHEET: ShotSheet | None = None
"""A sheet-drawing worker process's sheet figure, made at its start for the analysis it received."""


def _receive_analysis(analysis: Analysis) -> None:
    global _POOL_SHEET
    _POOL_SHEET = ShotSheet(analysis)


def _sheet_of_received(shot: ShotScore, path: Path) -> Path:
    assert _POOL_SHEET is not None  # made by _receive_analysis, the pool's initializer
    return _POOL_SHEET.write(shot, path)


def _sheets_in_pool(
    stack: contextlib.ExitStack, analysis: Analysis, jobs: list[tuple[ShotScore, Path]], workers: int
) -> list[Future[Path]]:
    """The shot sheets of ``jobs`` submitted to a pool of ``workers`` processes that ``stack`` closes (cancelling
    those not begun if it is left by an exception)."""
    from comfortkit.runtime.interrupts import deferred
    from comfortkit.runtime.pools import process_pool

    pool = stack.enter_context(process_pool(workers, initializer=_receive_analysis, initargs=(analysis,)))
    with deferred():
        return [pool.submit(_sheet_of_received, shot, path) for shot, path in jobs]


def _finished(futures: list[Future[Path]], on_shot: Callable[[], None] | None) -> list[Path]:
    """The paths of the pooled sheets, in the order of ``futures``, once all are written; ``on_shot()`` as each is."""
    from comfortkit.runtime.interrupts import as_completed

    for future in as_completed(futures):
        future.result()
        if on_shot:
            on_shot()
    return [future.result() for future in futures]
