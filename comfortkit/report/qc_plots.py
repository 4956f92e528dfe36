"""QC pictures: a strip per shot on the depth script, and a QC panel on each shot sheet.

The panel shows the worst analysed frame with its vertical-disparity vectors (the fitted model's
y_R - y_L on a grid, exaggerated to be seen) and the measures over the shot's analysed frames.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from comfortkit.analysis.result import Analysis
from comfortkit.comfort.scoring import ShotScore, worst_verdict
from comfortkit.qc.verdicts import is_qc_reason
from comfortkit.report.figures import VERDICT_COLOURS, few_ticks, show_picture

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.gridspec import SubplotSpec
    from matplotlib.quiver import Quiver


def qc_verdict(shot: ShotScore) -> str:
    """The worst verdict among a shot's QC reasons ('ok' when none warns or fails)."""
    return worst_verdict(r.split(":", 1)[0] for r in shot.reasons if is_qc_reason(r))


def draw_qc_strip(ax: Axes, analysis: Analysis) -> None:
    """A second verdict strip under the shot verdicts of the depth script: each shot's QC verdict (none with QC off)."""
    if not analysis.qc_shots:
        return
    for shot in analysis.shots:
        ax.axvspan(shot.start_s, shot.end_s, ymin=0.93, ymax=0.96, color=VERDICT_COLOURS[qc_verdict(shot)])
    ax.text(0.001, 0.945, "QC", transform=ax.transAxes, fontsize=6, va="center")


class QCPanel:
    """The shot sheet's QC panel in ``grid_cell`` of ``figure`` (report/shot_sheet.py), made once; ``show(shot)``
    puts a shot in it: the worst QC frame with its vertical-disparity vectors, and the measures over the shot."""

    MEASURES = (
        ("vertical_px", "vertical (px)", "#9467bd"),
        ("roll_deg", "roll (deg)", "#8c564b"),
        ("scale_pct", "scale (%)", "#e377c2"),
        ("luma_ratio", "luma ratio − 1 (%)", "#7f7f7f"),
    )

    def __init__(self, figure: Figure, grid_cell: SubplotSpec, analysis: Analysis):
        self.analysis = analysis
        sub = grid_cell.subgridspec(1, 2, width_ratios=[1.2, 1.6])
        self.image_ax, self.time_ax = figure.add_subplot(sub[0]), figure.add_subplot(sub[1])
        self.thumbnail = self.image_ax.imshow(np.zeros((2, 2, 3), np.uint8))
        self.arrows: Quiver | None = None  # made with the first frame shown: Quiver wants its grid
        self.image_ax.axis("off")
        self.lines = {
            name: self.time_ax.plot([], [], marker=".", color=colour, label=label)[0]
            for name, label, colour in self.MEASURES
        }
        self.time_ax.axhline(0, color="black", linewidth=0.8)
        self.time_ax.legend(fontsize=6, ncol=2)
        self.time_ax.set_xlabel("time (s)")
        self.time_ax.set_title("QC measures over the shot", fontsize=8, y=1.0)
        self.time_ax.grid(alpha=0.3)
        few_ticks(self.time_ax.xaxis, self.time_ax.yaxis)

    def show(self, shot: ShotScore) -> None:
        frames = self.analysis.frames.rows(shot.start_frame, shot.end_frame)
        measured = np.flatnonzero(np.isfinite(frames.vertical_px))
        worst = max(measured, key=lambda i: abs(frames.vertical_px[i]) + frames.vertical_p95_px[i], default=None)
        preview = self.analysis.cache.load_preview(int(frames.frame[worst])) if worst is not None else None
        self.thumbnail.set_visible(preview is not None)
        if self.arrows is not None:
            self.arrows.set_visible(preview is not None)
        if preview is not None:
            assert worst is not None  # a preview is loaded only for the worst frame
            row = {name: values[int(worst)] for name, values in frames.columns.items()}
            magnified = self._vector_field(preview[0], row)
            self.image_ax.set_title(
                f"vertical disparity (arrows x{magnified:.0f}), frame {row['frame']}: {row['vertical_px']:+.2f} px, "
                f"roll {row['roll_deg']:+.2f}°, scale {row['scale_pct']:+.2f} %",
                fontsize=7,
                y=1.0,
            )
        else:
            self.image_ax.set_title("geometry not measured", fontsize=8, y=1.0)
        times = frames.frame / self.analysis.source.info.fps
        for name, line in self.lines.items():
            line.set_data(times, (frames.luma_ratio - 1) * 100 if name == "luma_ratio" else frames.columns[name])
        self.time_ax.relim()
        self.time_ax.autoscale_view()
        if not len(frames):
            self.time_ax.set_xlim(shot.start_s, shot.end_s)

    def _vector_field(self, thumbnail: np.ndarray, qc: dict[str, float]) -> float:
        """The model's y_R - y_L (geometry.py; ``qc``: a frame's measures by name) on a 9x6 grid over the
        thumbnail, magnified so that the vertical limit (``vertical_max_px``) is 1/8 of the height: one scale for
        every shot, so a near-zero field stays near zero rather than noise blown up. A field past twice the limit
        is scaled down to keep the largest arrow at 1/4 of the height. Returns the magnification."""
        show_picture(self.thumbnail, thumbnail)
        height, width = thumbnail.shape[:2]
        x, y = np.meshgrid(np.linspace(0.08, 0.92, 9) * width, np.linspace(0.1, 0.9, 6) * height)
        cx, cy = (width - 1) / 2, (height - 1) / 2
        theta, magnification = math.radians(qc["roll_deg"]), 1 + qc["scale_pct"] / 100
        to_thumb = height / self.analysis.source.eye_height_px
        # vertical shift (thumbnail px) of the right eye at each grid point, from the fitted terms
        shift = (magnification * (-math.sin(theta) * (x - cx) + math.cos(theta) * (y - cy)) - (y - cy)) + (
            qc["vertical_px"] + qc["keystone"] * ((x - cx) / (width / 2)) * ((y - cy) / (height / 2))
        ) * to_thumb
        limit = self.analysis.settings.qc_limits.vertical_limit_px(self.analysis.source.eye_height_px) * to_thumb
        reference = max(limit, float(np.abs(shift).max()) / 2)  # thumbnail px drawn 1/8 of the height long
        if self.arrows is None:
            self.arrows = self.image_ax.quiver(
                x, y, np.zeros_like(shift), shift, angles="xy", scale_units="xy", color="yellow", width=0.004
            )
        self.arrows.set_offsets(np.c_[x.ravel(), y.ravel()])
        self.arrows.set_UVC(np.zeros_like(shift), shift)
        self.arrows.scale = reference / (height / 8)
        return height / 8 / reference
