"""What the report's pictures share: colours, the budget lines, PNG writing (matplotlib imported only by the
modules that draw with it, through report/agg.py).

Colours: red = in front of the screen (d > 0), blue = behind (d < 0), as in depth scripts.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from comfortkit.analysis.result import Analysis
from comfortkit.report.png import png_bytes
from comfortkit.runtime.writing import atomic_path

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

FRONT_COLOUR, BEHIND_COLOUR = "#d62728", "#1f77b4"
VERDICT_COLOURS = {"ok": "#2ca02c", "warn": "#ff7f0e", "fail": "#d62728"}
DPI = 110
"""Resolution of every report figure (dots per inch): a 15 in shot sheet is 1650 px wide."""


def budget_lines(ax: Axes, analysis: Analysis, horizontal: bool = True) -> None:
    """Screen plane, budget limits and divergence as lines at their %W values, labelled for a legend."""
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


def save_png(figure: Figure, path: Path) -> Path:
    """``figure`` drawn at its own dpi and written to ``path`` atomically (report/png.py)."""
    import cv2
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = figure.canvas
    assert isinstance(canvas, FigureCanvasAgg)  # pyplot's figures, on the Agg backend (report/agg.py)
    canvas.draw()
    data = png_bytes(cv2.cvtColor(np.asarray(canvas.buffer_rgba()), cv2.COLOR_RGBA2RGB))
    with atomic_path(path) as temporary:
        Path(temporary).write_bytes(data)
    return path
