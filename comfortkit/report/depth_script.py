"""The whole video's depth script (report/depth_script.png): the p1-p99 band over time, red in front and blue behind,
the median, the budget lines, the cuts and each shot's verdict and QC verdict (matplotlib, Agg)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from comfortkit.analysis.result import Analysis
from comfortkit.comfort.scoring import ShotScore
from comfortkit.report.agg import plt
from comfortkit.report.figures import (
    BEHIND_COLOUR,
    DPI,
    FRONT_COLOUR,
    VERDICT_COLOURS,
    budget_lines,
    save_png,
)
from comfortkit.report.qc_plots import draw_qc_strip

if TYPE_CHECKING:
    from matplotlib.axes import Axes

DEPTH_SCRIPT_MARGINS = {"left": 0.047, "right": 0.99, "top": 0.905, "bottom": 0.2}
"""The depth script's plot within its 12 x 4.5 in figure (fractions): room for the two-line title, the axis labels
and the legend under the plot. Fixed, as matplotlib's constrained layout cost a third of the picture's time."""
SHOT_LABEL_PT = 7
"""Size of the depth script's shot labels."""
SHOT_LABEL_GAP_PX = 8
"""Least room between two shot labels of the depth script; shots whose label would come closer go unnamed."""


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
