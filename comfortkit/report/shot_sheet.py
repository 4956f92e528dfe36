"""Shot sheets: the histogram against the budget, the worst frame with its signed disparity map and the
parallax angle over time; with QC, the QC panel below (report/qc_plots.py).

One figure serves every sheet a process draws. What is the same on every sheet (axes frames, axis labels, legends,
the colour bar's gradient) is drawn by matplotlib once and kept (``copy_from_bbox``); each shot restores it and adds
its own ink: the data as matplotlib artists drawn alone (``draw_artist``), ticks, grid lines, texts and pictures
straight into the pixels (report/sheet_ink.py). Legends sit above their panels, where no data can run under them.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import matplotlib
import numpy as np
from matplotlib.colors import Normalize

from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.result import Analysis
from comfortkit.comfort.histograms import BAR_EDGES_PCT, BAR_MARGIN_PCT, bar_shares_pct
from comfortkit.comfort.scoring import ShotScore
from comfortkit.report.agg import plt
from comfortkit.report.figures import (
    BEHIND_COLOUR,
    DPI,
    FRONT_COLOUR,
    VERDICT_COLOURS,
    budget_lines,
)
from comfortkit.report.png import png_bytes
from comfortkit.report.qc_plots import QCPanel
from comfortkit.report.sheet_ink import (
    PixelBox,
    Text,
    draw_artists,
    draw_texts,
    fitted,
    legend_above,
    panel_title,
    put_picture,
    time_plot,
    x_ticks,
    y_ticks,
)
from comfortkit.runtime.writing import atomic_path

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.typing import RcKeyType

WIDTH_IN, HEADER_IN, DEPTH_HEIGHT_IN, QC_HEIGHT_IN = 15.0, 1.2, 3.7, 3.1
"""The sheet's size (in): its width; the header (title and reasons), the depth panels' band and the QC panel's
band, top to bottom."""
SHEET_AXES = (
    (0.05, 0.6 / DEPTH_HEIGHT_IN, 0.26, 2.4 / DEPTH_HEIGHT_IN),
    (0.355, 0.6 / DEPTH_HEIGHT_IN, 0.25, 2.4 / DEPTH_HEIGHT_IN),
    (0.612, 0.6 / DEPTH_HEIGHT_IN, 0.008, 2.4 / DEPTH_HEIGHT_IN),
    (0.735, 0.6 / DEPTH_HEIGHT_IN, 0.25, 2.4 / DEPTH_HEIGHT_IN),
)
"""Boxes (left, bottom, width, height as fractions of the width and of the depth band) of the histogram, the worst
frame, its colour bar and the angle over time."""
TITLE_PT, REASON_PT, LABEL_PT = 14.0, 10.5, 9.0
REASON_LINES, REASON_WRAP_CHARS = 5, 180
"""Reasons under the title: at most 5 lines of at most 180 characters (the sheet's width at 10.5 pt), then
'+N more'."""
SHEET_RC: dict[RcKeyType, Any] = {"text.hinting": "no_hinting"}
"""Matplotlib settings the sheet's fixed part is drawn with: text unhinted, as Pillow draws the rest."""
OVERLAY_ALPHA = 0.6
"""Opacity of the disparity colours over the worst frame."""


def _rgb(hex_colour: str) -> tuple[int, int, int]:
    return int(hex_colour[1:3], 16), int(hex_colour[3:5], 16), int(hex_colour[5:7], 16)


class ShotSheet:
    """The sheet figure for ``analysis``; ``write(shot, path)`` draws one shot's sheet into it and saves it."""

    def __init__(self, analysis: Analysis):
        self.analysis = analysis
        qc = bool(analysis.qc_shots)
        self.height_in = HEADER_IN + DEPTH_HEIGHT_IN + (QC_HEIGHT_IN if qc else 0.0)
        self.figure = plt.figure(figsize=(WIDTH_IN, self.height_in), dpi=DPI)
        base = QC_HEIGHT_IN if qc else 0.0
        self.hist_ax, self.image_ax, self.colour_ax, self.time_ax = (
            self.figure.add_axes(
                (
                    left,
                    (base + bottom * DEPTH_HEIGHT_IN) / self.height_in,
                    width,
                    box_h * DEPTH_HEIGHT_IN / self.height_in,
                )
            )
            for left, bottom, width, box_h in SHEET_AXES
        )
        self.dynamic: dict[Axes, list[Artist]] = {self.hist_ax: [], self.time_ax: []}
        self._build_histogram()
        self._build_worst_frame()
        self._build_angles()
        self.qc = QCPanel(self.figure, analysis, base / self.height_in) if qc else None
        groups: list[list[Artist]] = [*self.dynamic.values(), *(self.qc.dynamic.values() if self.qc else [])]
        for artist in (artist for group in groups for artist in group):
            artist.set_animated(True)  # left out of the fixed part, drawn per shot
        with matplotlib.rc_context(SHEET_RC):
            self.figure.canvas.draw()
        canvas: Any = self.figure.canvas
        self.background = canvas.copy_from_bbox(self.figure.bbox)
        self.height_px = round(self.height_in * DPI)
        self.boxes = {
            ax: PixelBox.of(ax, self.height_px) for ax in (self.hist_ax, self.image_ax, self.colour_ax, self.time_ax)
        }
        if self.qc:
            self.qc.measure_boxes(self.height_px)

    def _build_histogram(self) -> None:
        ax = self.hist_ax
        self.bar_centres_pct = (BAR_EDGES_PCT[:-1] + BAR_EDGES_PCT[1:]) / 2
        empty = np.zeros(len(BAR_EDGES_PCT) - 1)
        before = len(ax.lines)
        self.front_bars = ax.stairs(empty, BAR_EDGES_PCT, fill=True, color=FRONT_COLOUR)
        self.behind_bars = ax.stairs(empty, BAR_EDGES_PCT, fill=True, color=BEHIND_COLOUR)
        budget_lines(ax, self.analysis, horizontal=False)
        legend_above(ax, 2, column_spacing=1.0)
        self.extreme_marks = [ax.axvline(0, color="black", linestyle="-.", linewidth=0.8) for _ in ("p1", "p99")]
        self.dynamic[ax] += [self.front_bars, self.behind_bars, *ax.lines[before:]]
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("disparity (%W)   + in front / − behind", labelpad=22)
        ax.set_ylabel("pixels (%)", labelpad=34)

    def _build_worst_frame(self) -> None:
        self.colour_map = matplotlib.colormaps["RdBu_r"]
        bar = self.figure.colorbar(
            matplotlib.cm.ScalarMappable(Normalize(-1.0, 1.0), self.colour_map), cax=self.colour_ax
        )
        bar.set_ticks([])
        bar.set_label("disparity (%W)", labelpad=38)
        self.colour_bar = bar
        self.image_ax.axis("off")

    def _build_angles(self) -> None:
        ax, analysis = self.time_ax, self.analysis
        self.p99_line = ax.plot([], [], color=FRONT_COLOUR, marker=".", label="p99 angle")[0]
        self.p1_line = ax.plot([], [], color=BEHIND_COLOUR, marker=".", label="p1 angle")[0]
        limits = analysis.limits
        self.limit_angles_deg = [
            float(analysis.display.parallax_angle_deg(pct))
            for pct in (limits.front_max_pct, -limits.behind_max_pct)
            if math.isfinite(pct)
        ]
        guides = [
            ax.axhline(angle, color=colour, linestyle="--", linewidth=1)
            for angle, colour in zip(self.limit_angles_deg, (FRONT_COLOUR, BEHIND_COLOUR), strict=False)
        ]
        guides.append(ax.axhline(0, color="black", linewidth=0.8))
        legend_above(ax, 2, column_spacing=1.0)
        self.dynamic[ax] += [*guides, self.p99_line, self.p1_line]
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("time (s)", labelpad=22)
        ax.set_ylabel("parallax angle (deg)", labelpad=34)

    def write(self, shot: ShotScore, path: Path) -> Path:
        """Draw ``shot``'s sheet and write it to ``path`` (PNG, atomically)."""
        canvas: Any = self.figure.canvas
        canvas.restore_region(self.background)
        buffer = np.asarray(canvas.buffer_rgba())
        frames = self.analysis.frames.rows(shot.start_frame, shot.end_frame)
        texts = self._header(buffer, shot)
        texts += self._show_histogram(buffer, shot, frames)
        texts += self._show_worst_frame(buffer, shot, frames)
        texts += self._show_angles(buffer, shot, frames)
        if self.qc is not None:
            texts += self.qc.show(buffer, shot)
        picture = draw_texts(cv2.cvtColor(buffer, cv2.COLOR_RGBA2RGB), texts)
        data = png_bytes(picture)
        with atomic_path(path) as temporary:
            Path(temporary).write_bytes(data)
        return path

    def close(self) -> None:
        plt.close(self.figure)

    def _header(self, buffer: np.ndarray, shot: ShotScore) -> list[Text]:
        """A band across the sheet in the verdict's colour with the title, the reasons under it."""
        band = round(0.42 * DPI)
        buffer[:band, :, :3] = _rgb(VERDICT_COLOURS[shot.verdict])
        title = (
            f"Shot {shot.shot}: {shot.verdict.upper()}    {shot.start_s:.2f}–{shot.end_s:.2f} s, "
            f"frames {shot.start_frame}–{shot.end_frame}    {self.analysis.source.info.path.name}"
        )
        return [
            Text(0.15 * DPI, band / 2, title, TITLE_PT, "lm", (255, 255, 255), bold=True),
            Text(0.15 * DPI, band + 0.1 * DPI, reason_lines(shot.reasons), REASON_PT, colour=(40, 40, 40)),
        ]

    def _panel_title(self, ax: Axes, text: str) -> Text:
        return panel_title(self.boxes[ax].left, self.boxes[ax].top, text)

    def _show_histogram(self, buffer: np.ndarray, shot: ShotScore, frames: FrameTable) -> list[Text]:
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
        low, high = min(span, default=-1.0) - 1.0, max(span, default=1.0) + 1.0
        top = 1.12 * float(share.max()) if share.any() else 1.0  # room above the tallest bar
        ax.set_xlim(low, high)
        ax.set_ylim(0.0, top)
        box = self.boxes[ax]
        texts = x_ticks(buffer, box, low, high) + y_ticks(buffer, box, 0.0, top)
        for value, line, name in zip((p1, p99), self.extreme_marks, ("p1", "p99"), strict=True):
            line.set_visible(math.isfinite(value))
            if math.isfinite(value):
                line.set_xdata([value, value])
                column = float(ax.transData.transform((value, 0.0))[0])
                texts.append(Text(column + 3, box.top + 3, name, LABEL_PT, "lt"))
        draw_artists(ax, self.dynamic[ax])
        texts.append(self._panel_title(ax, "pixels by disparity, over the shot's analysed frames"))
        return texts

    def _show_worst_frame(self, buffer: np.ndarray, shot: ShotScore, frames: FrameTable) -> list[Text]:
        preview = self.analysis.cache.load_preview(shot.worst_frame)
        measured = frames.measured_frame[frames.frame == shot.worst_frame]
        held = f", held: frame {int(measured[0])}'s" if len(measured) and measured[0] != shot.worst_frame else ""
        title = f"worst frame {shot.worst_frame}{held} (red in front, blue behind)"
        if preview is None:
            return [self._panel_title(self.image_ax, title)]
        thumbnail, disparity = preview
        finite = np.abs(disparity[np.isfinite(disparity)])
        limit = max(0.5, float(np.percentile(finite, 99))) if finite.size else 1.0  # robust colour range
        colours = self.colour_map(np.clip(np.nan_to_num(disparity, nan=0.0) / (2 * limit) + 0.5, 0, 1))[..., :3] * 255
        alpha = np.where(np.isfinite(disparity), OVERLAY_ALPHA, 0.0)[..., None]
        blended = (thumbnail * (1 - alpha) + colours * alpha + 0.5).astype(np.uint8)
        area = fitted(self.boxes[self.image_ax], thumbnail.shape[1], thumbnail.shape[0])
        put_picture(buffer, area, blended)
        return [
            panel_title(area.left, area.top, title, gap_in=0.1),
            *y_ticks(buffer, self.boxes[self.colour_ax], -limit, limit, right=True),
        ]

    def _show_angles(self, buffer: np.ndarray, shot: ShotScore, frames: FrameTable) -> list[Text]:
        ax = self.time_ax
        self.p99_line.set_data(frames.time_s, frames.angle_p99_deg)
        self.p1_line.set_data(frames.time_s, frames.angle_p1_deg)
        values = np.r_[frames.angle_p1_deg, frames.angle_p99_deg, self.limit_angles_deg, 0.0]
        texts = time_plot(buffer, ax, self.boxes[ax], shot.start_s, shot.end_s, values, self.dynamic[ax])
        held = int(frames.held().sum())
        held_note = f", {held} of {len(frames)} held" if held else ""
        texts.append(self._panel_title(ax, f"parallax angle, frames {shot.start_frame}–{shot.end_frame}{held_note}"))
        return texts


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
