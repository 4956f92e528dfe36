"""QC pictures: a strip per shot on the depth script, and a QC panel on each shot sheet.

The panel shows the worst analysed frame with its vertical-disparity vectors (the fitted model's
y_R - y_L on a grid, exaggerated to be seen; "no measurable vertical offset" where they would be dots) and the
measures over the shot's analysed frames.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import cv2
import numpy as np

from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.result import Analysis
from comfortkit.comfort.scoring import ShotScore, worst_verdict
from comfortkit.qc.verdicts import is_qc_reason
from comfortkit.report.figures import VERDICT_COLOURS
from comfortkit.report.sheet_ink import (
    PANEL_TITLE_PT,
    PixelBox,
    Text,
    fitted,
    legend_above,
    panel_title,
    put_picture,
    time_plot,
)

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def qc_verdict(shot: ShotScore) -> str:
    """The worst verdict among a shot's QC reasons ('ok' when none warns or fails)."""
    return worst_verdict(r.split(":", 1)[0] for r in shot.reasons if is_qc_reason(r))


def draw_qc_strip(ax: Axes, analysis: Analysis) -> None:
    """A second verdict strip under the shot verdicts of the depth script: each shot's QC verdict (none with QC off)."""
    if not analysis.qc_shots:
        return
    for verdict, colour in VERDICT_COLOURS.items():  # one collection per verdict: fast for thousands of shots
        spans = [(s.start_s, s.end_s - s.start_s) for s in analysis.shots if qc_verdict(s) == verdict]
        if spans:
            ax.broken_barh(spans, (0.93, 0.03), transform=ax.get_xaxis_transform(), color=colour)
    ax.text(0.001, 0.945, "QC", transform=ax.transAxes, fontsize=6, va="center")


QC_AXES = ((0.05, 0.55, 0.36, 1.95), (0.47, 0.55, 0.515, 1.95))
"""Boxes of the QC panel's frame and measures: left and width as fractions of the sheet's width, bottom and height
in inches within the QC band."""
ARROW_RGB = (255, 221, 0)
NO_OFFSET_PX = 6.0
"""Arrows shorter than this (px on the sheet) would read as dots: the frame says "no measurable vertical offset"
instead."""


def to_thumb_px(thumbnail_height_px: int, analysis: Analysis) -> float:
    """Thumbnail px per px of the eye."""
    return thumbnail_height_px / analysis.source.eye_height_px


class QCPanel:
    """The shot sheet's QC panel in the bottom ``band`` (fraction of the height) of ``figure`` (report/shot_sheet.py),
    made once; ``show(buffer, shot)`` draws a shot in it: the worst QC frame with its vertical-disparity vectors, and
    the measures over the shot."""

    MEASURES = (
        ("vertical_px", "vertical (px)", "#9467bd"),
        ("roll_deg", "roll (deg)", "#8c564b"),
        ("scale_pct", "scale (%)", "#e377c2"),
        ("luma_ratio", "luma ratio − 1 (%)", "#7f7f7f"),
    )

    def __init__(self, figure: Figure, analysis: Analysis, band: float):
        self.analysis = analysis
        height_in = figure.get_size_inches()[1]
        self.image_ax, self.time_ax = (
            figure.add_axes((left, bottom / height_in, width, box_h / height_in))
            for left, bottom, width, box_h in QC_AXES
        )
        assert band * height_in >= QC_AXES[0][1] + QC_AXES[0][3]  # the panel fits its band
        self.image_ax.axis("off")
        self.lines = {
            name: self.time_ax.plot([], [], marker=".", color=colour, label=label)[0]
            for name, label, colour in self.MEASURES
        }
        zero = self.time_ax.axhline(0, color="black", linewidth=0.8)
        legend_above(self.time_ax, 4)
        self.time_ax.set_xticks([])
        self.time_ax.set_yticks([])
        self.time_ax.set_xlabel("time (s)", labelpad=22)
        self.dynamic: dict[Axes, list[Artist]] = {self.time_ax: [zero, *self.lines.values()]}
        self.boxes: dict[Axes, PixelBox] = {}

    def measure_boxes(self, height_px: int) -> None:
        """The panel's axes in the sheet's pixels, once the figure has been drawn."""
        self.boxes = {ax: PixelBox.of(ax, height_px) for ax in (self.image_ax, self.time_ax)}

    def show(self, buffer: np.ndarray, shot: ShotScore) -> list[Text]:
        """Draw ``shot`` into the sheet's RGBA ``buffer``; the texts to add."""
        frames = self.analysis.frames.rows(shot.start_frame, shot.end_frame)
        measured = np.flatnonzero(np.isfinite(frames.vertical_px))
        worst = max(measured, key=lambda i: abs(frames.vertical_px[i]) + frames.vertical_p95_px[i], default=None)
        preview = self.analysis.cache.load_preview(int(frames.frame[worst])) if worst is not None else None
        image_box = self.boxes[self.image_ax]
        texts: list[Text] = []
        if preview is not None:
            assert worst is not None  # a preview is loaded only for the worst frame
            row = {name: values[int(worst)] for name, values in frames.columns.items()}
            thumbnail = preview[0]
            area = fitted(image_box, thumbnail.shape[1], thumbnail.shape[0])
            put_picture(buffer, area, thumbnail)
            points, shift, magnified = self.vector_field(thumbnail.shape[1], thumbnail.shape[0], row)
            to_sheet = area.height / thumbnail.shape[0]
            measures = (
                f"frame {row['frame']}: {row['vertical_px']:+.2f} px, roll {row['roll_deg']:+.2f}°, "
                f"scale {row['scale_pct']:+.2f} %"
            )
            if float(np.abs(shift).max()) * magnified * to_sheet < NO_OFFSET_PX:  # arrows would be dots
                largest = float(np.abs(shift).max()) / to_thumb_px(thumbnail.shape[0], self.analysis)
                title = f"no measurable vertical offset (at most {largest:.2f} px)\n{measures}"
            else:
                for (x, y), dy in zip(points, shift.ravel(), strict=True):
                    start = (round(area.left + x * to_sheet), round(area.top + y * to_sheet))
                    end = (start[0], round(start[1] + dy * magnified * to_sheet))
                    cv2.arrowedLine(buffer, start, end, (*ARROW_RGB, 255), 2, cv2.LINE_AA, tipLength=0.3)
                title = f"vertical disparity (arrows x{magnified:.0f})\n{measures}"
            texts.append(panel_title(area.left, area.top, title, gap_in=0.1))
        else:
            texts.append(Text(image_box.left, image_box.top, "geometry not measured", PANEL_TITLE_PT, "lt"))
        texts += self._show_measures(buffer, shot, frames)
        return texts

    def _show_measures(self, buffer: np.ndarray, shot: ShotScore, frames: FrameTable) -> list[Text]:
        times = frames.frame / self.analysis.source.info.fps
        values = []
        for name, line in self.lines.items():
            series = (frames.luma_ratio - 1) * 100 if name == "luma_ratio" else frames.columns[name]
            line.set_data(times, series)
            values.append(np.asarray(series, dtype=np.float64))
        ax, box = self.time_ax, self.boxes[self.time_ax]
        found = np.concatenate([*values, [0.0]])
        texts = time_plot(buffer, ax, box, shot.start_s, shot.end_s, found, self.dynamic[ax])
        texts.append(panel_title(box.left, box.top, "QC measures over the shot"))
        return texts

    def vector_field(self, width: int, height: int, qc: dict[str, float]) -> tuple[np.ndarray, np.ndarray, float]:
        """The model's y_R - y_L (geometry.py; ``qc``: a frame's measures by name) on a 9x6 grid over a ``width`` x
        ``height`` thumbnail: the grid points (x, y), the shifts (thumbnail px) and the magnification that draws the
        vertical limit (``vertical_max_px``) 1/8 of the height long: one scale for every shot, so a near-zero field
        stays near zero rather than noise blown up. A field past twice the limit is scaled down to keep the largest
        arrow at 1/4 of the height."""
        x, y = np.meshgrid(np.linspace(0.08, 0.92, 9) * width, np.linspace(0.1, 0.9, 6) * height)
        cx, cy = (width - 1) / 2, (height - 1) / 2
        theta, magnification = math.radians(qc["roll_deg"]), 1 + qc["scale_pct"] / 100
        to_thumb = to_thumb_px(height, self.analysis)
        # vertical shift (thumbnail px) of the right eye at each grid point, from the fitted terms
        shift = (magnification * (-math.sin(theta) * (x - cx) + math.cos(theta) * (y - cy)) - (y - cy)) + (
            qc["vertical_px"] + qc["keystone"] * ((x - cx) / (width / 2)) * ((y - cy) / (height / 2))
        ) * to_thumb
        limit = self.analysis.settings.qc_limits.vertical_limit_px(self.analysis.source.eye_height_px) * to_thumb
        reference = max(limit, float(np.abs(shift).max()) / 2)  # thumbnail px drawn 1/8 of the height long
        return np.c_[x.ravel(), y.ravel()], shift, height / 8 / reference
