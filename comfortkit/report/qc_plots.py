"""QC pictures: a strip per shot on the depth script, and a QC panel on each shot sheet.

The panel shows the worst analysed frame with its vertical-disparity vectors (the fitted model's
y_R - y_L on a grid, exaggerated to be seen) and the measures over the shot's analysed frames.
"""

from __future__ import annotations

import math

import numpy as np

from comfortkit.comfort.scoring import ShotScore, worst_verdict
from comfortkit.pipeline import Analysis
from comfortkit.qc.verdicts import is_qc_reason


def qc_verdict(shot: ShotScore) -> str:
    """The worst verdict among a shot's QC reasons ('ok' when none warns or fails)."""
    return worst_verdict(
        r.split(":", 1)[0] for r in shot.reasons if is_qc_reason(r) and not r.startswith("not measured")
    )


def sheet_figure(analysis: Analysis, depth_boxes, depth_height_in: float = 4.2, qc_height_in: float = 3.4):
    """The shot sheet's figure: (figure, the depth axes at ``depth_boxes`` (fractions of a ``depth_height_in`` tall
    figure), the grid cell of the QC panel below them, or None with QC off). Fixed boxes, no constrained layout."""
    import matplotlib.pyplot as plt

    extra = qc_height_in if analysis.qc_shots else 0.0
    height = depth_height_in + extra
    figure = plt.figure(figsize=(15, height))
    axes = [
        figure.add_axes((left, (bottom * depth_height_in + extra) / height, width, box_h * depth_height_in / height))
        for left, bottom, width, box_h in depth_boxes
    ]
    if not analysis.qc_shots:
        return figure, axes, None
    cell = figure.add_gridspec(1, 1, left=0.045, right=0.99, bottom=0.6 / height, top=(extra - 0.45) / height)[0]
    return figure, axes, cell


def draw_qc_strip(ax, analysis: Analysis) -> None:
    """A second verdict strip under the shot verdicts of the depth script: each shot's QC verdict (none with QC off)."""
    from comfortkit.report.plots import VERDICT_COLOURS

    if not analysis.qc_shots:
        return
    for shot in analysis.shots:
        ax.axvspan(shot.start_s, shot.end_s, ymin=0.93, ymax=0.96, color=VERDICT_COLOURS[qc_verdict(shot)])
    ax.text(0.001, 0.945, "QC", transform=ax.transAxes, fontsize=6, va="center")


def draw_qc_panel(figure, grid_cell, analysis: Analysis, shot: ShotScore) -> None:
    """Worst QC frame with vertical-disparity vectors, and the measures over the shot's frames."""
    frames = analysis.frames.rows(shot.start_frame, shot.end_frame)
    sub = grid_cell.subgridspec(1, 2, width_ratios=[1.2, 1.6])
    image_ax, time_ax = figure.add_subplot(sub[0]), figure.add_subplot(sub[1])
    measured = np.flatnonzero(np.isfinite(frames.vertical_px))
    worst = max(measured, key=lambda i: abs(frames.vertical_px[i]) + frames.vertical_p95_px[i], default=None)
    preview = analysis.cache.load_preview(int(frames.frame[worst])) if worst is not None else None
    if preview is not None:
        row = {name: values[worst] for name, values in frames.columns.items()}
        magnified = _vector_field(image_ax, preview[0], row, analysis.source.eye_height_px)
        image_ax.set_title(
            f"vertical disparity (arrows x{magnified:.0f}), frame {row['frame']}: {row['vertical_px']:+.2f} px, "
            f"roll {row['roll_deg']:+.2f}°, scale {row['scale_pct']:+.2f} %",
            fontsize=7,
        )
    else:
        image_ax.set_title("geometry not measured", fontsize=8)
    image_ax.axis("off")
    if len(frames):
        times = frames.frame / analysis.source.info.fps
        for name, label, colour in (
            ("vertical_px", "vertical (px)", "#9467bd"),
            ("roll_deg", "roll (deg)", "#8c564b"),
            ("scale_pct", "scale (%)", "#e377c2"),
        ):
            time_ax.plot(times, frames.columns[name], marker=".", color=colour, label=label)
        time_ax.plot(times, (frames.luma_ratio - 1) * 100, marker=".", color="#7f7f7f", label="luma ratio − 1 (%)")
        time_ax.axhline(0, color="black", linewidth=0.8)
        time_ax.legend(fontsize=6, ncol=2)
    time_ax.set_xlabel("time (s)")
    time_ax.set_title("QC measures over the shot", fontsize=8)
    time_ax.grid(alpha=0.3)


def _vector_field(ax, thumbnail: np.ndarray, qc: dict[str, float], eye_height_px: int) -> float:
    """The model's y_R - y_L (geometry.py; ``qc``: a frame's measures by name) on a 9x6 grid over the thumbnail,
    magnified so the largest is 1/8 of the height; returns the magnification."""
    ax.imshow(thumbnail)
    height, width = thumbnail.shape[:2]
    x, y = np.meshgrid(np.linspace(0.08, 0.92, 9) * width, np.linspace(0.1, 0.9, 6) * height)
    cx, cy = (width - 1) / 2, (height - 1) / 2
    theta, magnification = math.radians(qc["roll_deg"]), 1 + qc["scale_pct"] / 100
    to_thumb = height / eye_height_px
    # vertical shift (thumbnail px) of the right eye at each grid point, from the fitted terms
    shift = (magnification * (-math.sin(theta) * (x - cx) + math.cos(theta) * (y - cy)) - (y - cy)) + (
        qc["vertical_px"] + qc["keystone"] * ((x - cx) / (width / 2)) * ((y - cy) / (height / 2))
    ) * to_thumb
    largest = max(1e-6, float(np.abs(shift).max()))
    ax.quiver(
        x,
        y,
        np.zeros_like(shift),
        shift,
        angles="xy",
        scale_units="xy",
        scale=largest / (height / 8),
        color="yellow",
        width=0.004,
    )
    return height / 8 / largest
