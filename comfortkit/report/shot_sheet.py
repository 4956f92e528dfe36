"""Shot sheets: the histogram against the budget, the worst frame with its signed disparity map and the
parallax angle over time; with QC, the QC panel below (report/qc_plots.py).

One figure serves every sheet a process draws: its axes, budget lines, legends and labels are made
once and each shot only updates the data, texts and limits. A sheet (1650x836 px) took 0.55 s with a
new figure each time; reused, with unhinted text and OpenCV's PNG encoder, 0.27-0.29 s; with at most five
tick intervals an axis (figures.few_ticks), 15-20 % less CPU again (one process, 2-core x86_64; the whole
report: benchmarks/results/film_speed.md).
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import TwoSlopeNorm

from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.result import Analysis
from comfortkit.comfort.histograms import BAR_EDGES_PCT, BAR_MARGIN_PCT, bar_shares_pct
from comfortkit.comfort.scoring import ShotScore
from comfortkit.report.figures import (
    BEHIND_COLOUR,
    DPI,
    FRONT_COLOUR,
    VERDICT_COLOURS,
    budget_lines,
    few_ticks,
    save_png,
    show_picture,
)
from comfortkit.report.qc_plots import QCPanel

if TYPE_CHECKING:
    from matplotlib.typing import RcKeyType

SHEET_AXES = (
    (0.045, 0.1, 0.26, 0.54),
    (0.35, 0.1, 0.27, 0.54),
    (0.625, 0.1, 0.008, 0.54),
    (0.755, 0.1, 0.235, 0.54),
)
"""Boxes of the depth panels (fractions of their 4.8 in band): histogram, worst frame, its colour bar, angle over
time; above them the title and the reasons. Fixed rather than constrained layout, which took a third of a sheet's
time."""
DEPTH_HEIGHT_IN, QC_HEIGHT_IN, WIDTH_IN = 4.8, 3.4, 15.0
"""The sheet's size (in): the depth panels' band, the QC panel's below it, the width."""
REASON_LINES, REASON_WRAP_CHARS, REASON_FONT_PT = 7, 190, 8.5
"""Reasons under the title: at most 7 lines of at most 190 characters (about the sheet's width at 8.5 pt), then
'+N more'."""
SHEET_RC: dict[RcKeyType, Any] = {"text.hinting": "no_hinting"}
"""Matplotlib settings a sheet is drawn with: text unhinted, a fifth of a sheet's time less (its ~900 glyphs
dominate), no change worth seeing at 110 dpi."""


class ShotSheet:
    """The sheet figure for ``analysis``; ``write(shot, path)`` draws one shot's sheet into it and saves it."""

    def __init__(self, analysis: Analysis):
        self.analysis = analysis
        extra = QC_HEIGHT_IN if analysis.qc_shots else 0.0
        height = DEPTH_HEIGHT_IN + extra
        self.figure = plt.figure(figsize=(WIDTH_IN, height), dpi=DPI)
        self.hist_ax, self.image_ax, self.colour_ax, self.time_ax = (
            self.figure.add_axes(
                (left, (bottom * DEPTH_HEIGHT_IN + extra) / height, width, box_h * DEPTH_HEIGHT_IN / height)
            )
            for left, bottom, width, box_h in SHEET_AXES
        )
        self.title = self.figure.text(0.01, 0.995, "", fontsize=13, fontweight="bold", ha="left", va="top")
        self.reasons = self.figure.text(
            0.01, 1.0 - 0.33 / height, "", fontsize=REASON_FONT_PT, ha="left", va="top", linespacing=1.25
        )
        self._build_histogram()
        self._build_worst_frame()
        self._build_angles()
        self.qc: QCPanel | None = None
        if analysis.qc_shots:
            cell = self.figure.add_gridspec(
                1, 1, left=0.045, right=0.99, bottom=0.6 / height, top=(extra - 0.45) / height
            )[0]
            self.qc = QCPanel(self.figure, cell, analysis)
        few_ticks(self.hist_ax.xaxis, self.hist_ax.yaxis, self.colour_ax.yaxis, self.time_ax.xaxis, self.time_ax.yaxis)

    def _build_histogram(self) -> None:
        ax = self.hist_ax
        self.bar_centres_pct = (BAR_EDGES_PCT[:-1] + BAR_EDGES_PCT[1:]) / 2
        empty = np.zeros(len(BAR_EDGES_PCT) - 1)
        self.front_bars = ax.stairs(empty, BAR_EDGES_PCT, fill=True, color=FRONT_COLOUR)
        self.behind_bars = ax.stairs(empty, BAR_EDGES_PCT, fill=True, color=BEHIND_COLOUR)
        budget_lines(ax, self.analysis, horizontal=False)
        ax.legend(fontsize=6, loc="upper left")
        self.extreme_marks = [
            (ax.axvline(0, color="black", linestyle="-.", linewidth=0.8), ax.text(0, 0, name, fontsize=7, ha="center"))
            for name in ("p1", "p99")
        ]
        ax.set_xlabel("disparity (%W)   + in front / − behind")
        ax.set_ylabel("pixels (%)")

    def _build_worst_frame(self) -> None:
        self.thumbnail = self.image_ax.imshow(np.zeros((2, 2, 3), np.uint8))
        self.overlay = self.image_ax.imshow(np.zeros((2, 2), np.float32), cmap="RdBu_r", alpha=0.6)
        self.colour_bar = self.figure.colorbar(self.overlay, cax=self.colour_ax, label="disparity (%W)")
        self.image_ax.axis("off")

    def _build_angles(self) -> None:
        ax, analysis = self.time_ax, self.analysis
        self.p99_line = ax.plot([], [], color=FRONT_COLOUR, marker=".", label="p99 angle")[0]
        self.p1_line = ax.plot([], [], color=BEHIND_COLOUR, marker=".", label="p1 angle")[0]
        limits = analysis.limits
        for pct, colour in ((limits.front_max_pct, FRONT_COLOUR), (-limits.behind_max_pct, BEHIND_COLOUR)):
            if math.isfinite(pct):
                ax.axhline(float(analysis.display.parallax_angle_deg(pct)), color=colour, linestyle="--", linewidth=1)
        ax.axhline(0, color="black", linewidth=0.8)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("parallax angle (deg)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)

    def write(self, shot: ShotScore, path: Path) -> Path:
        frames = self.analysis.frames.rows(shot.start_frame, shot.end_frame)
        self._show_histogram(shot, frames)
        self._show_worst_frame(shot, frames)
        self._show_angles(shot, frames)
        self.title.set_text(
            f"Shot {shot.shot}: {shot.verdict.upper()}   {shot.start_s:.2f}–{shot.end_s:.2f} s, "
            f"frames {shot.start_frame}–{shot.end_frame}"
        )
        self.title.set_color(VERDICT_COLOURS[shot.verdict])
        self.reasons.set_text(reason_lines(shot.reasons))
        if self.qc is not None:
            self.qc.show(shot)
        with matplotlib.rc_context(SHEET_RC):
            return save_png(self.figure, path)

    def close(self) -> None:
        plt.close(self.figure)

    def _show_histogram(self, shot: ShotScore, frames: FrameTable) -> None:
        ax, x = self.hist_ax, self.bar_centres_pct
        share = bar_shares_pct(frames.histograms.summed())
        p1, p99 = shot.disp_p1_pct, shot.disp_p99_pct
        if math.isfinite(p1):
            share = np.where((x > p1 - BAR_MARGIN_PCT) & (x < p99 + BAR_MARGIN_PCT), share, 0.0)
        self.front_bars.set_data(np.where(x > 0, share, 0.0))
        self.behind_bars.set_data(np.where(x > 0, 0.0, share))
        limits = self.analysis.limits
        span = [v for v in (limits.front_max_pct, -limits.behind_max_pct) if math.isfinite(v)]
        span += [p1, p99] if math.isfinite(p1) else list(x[share > 0][[0, -1]]) if share.any() else []
        ax.set_xlim(min(span, default=-1.0) - 1.0, max(span, default=1.0) + 1.0)
        top = 1.05 * float(share.max()) if share.any() else 1.0
        ax.set_ylim(0.0, top)
        for value, (line, label) in zip((p1, p99), self.extreme_marks, strict=True):
            shown = math.isfinite(value)
            line.set_visible(shown)
            label.set_visible(shown)
            if shown:
                line.set_xdata([value, value])
                label.set_position((value, top * 0.95))

    def _show_worst_frame(self, shot: ShotScore, frames: FrameTable) -> None:
        preview = self.analysis.cache.load_preview(shot.worst_frame)
        measured = frames.measured_frame[frames.frame == shot.worst_frame]
        held = f", held: frame {int(measured[0])}'s" if len(measured) and measured[0] != shot.worst_frame else ""
        for artist in (self.thumbnail, self.overlay, self.colour_ax):
            artist.set_visible(preview is not None)
        if preview is not None:
            thumbnail, disparity = preview
            show_picture(self.thumbnail, thumbnail)
            finite = np.abs(disparity[np.isfinite(disparity)])
            limit = max(0.5, float(np.percentile(finite, 99))) if finite.size else 1.0  # robust colour range
            show_picture(self.overlay, np.ma.masked_invalid(disparity))
            self.overlay.set_norm(TwoSlopeNorm(0.0, -limit, limit))
            self.colour_bar.update_normal(self.overlay)
        self.image_ax.set_title(f"worst frame {shot.worst_frame}{held} (red in front, blue behind)", fontsize=9, y=1.0)

    def _show_angles(self, shot: ShotScore, frames: FrameTable) -> None:
        ax = self.time_ax
        self.p99_line.set_data(frames.time_s, frames.angle_p99_deg)
        self.p1_line.set_data(frames.time_s, frames.angle_p1_deg)
        ax.relim()
        ax.autoscale_view()
        if not len(frames):
            ax.set_xlim(shot.start_s, shot.end_s)
        held = int(frames.held().sum())
        held_note = f"; {held} of {len(frames)} held" if held else ""
        ax.set_title(
            f"frames {shot.start_frame}–{shot.end_frame} ({shot.start_s:.2f}–{shot.end_s:.2f} s){held_note}",
            fontsize=9,
            y=1.0,
        )


def reason_lines(reasons: tuple[str, ...]) -> str:
    """A sheet's reasons, each wrapped to REASON_WRAP_CHARS, at most REASON_LINES lines (the rest: '+N more')."""
    if not reasons:
        return "within budget"
    lines: list[str] = []
    for shown, reason in enumerate(reasons):
        wrapped = textwrap.wrap(reason, REASON_WRAP_CHARS, subsequent_indent="    ")
        if len(lines) + len(wrapped) > REASON_LINES - (shown < len(reasons) - 1):
            lines.append(f"+{len(reasons) - shown} more (all in shots.csv and index.html)")
            break
        lines += wrapped
    return "\n".join(lines)
