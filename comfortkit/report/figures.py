"""What the report's matplotlib pictures share: colours, the budget lines, PNG writing.

Colours: red = in front of the screen (d > 0), blue = behind (d < 0), as in depth scripts.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib
import numpy as np

matplotlib.use("Agg")

from comfortkit.analysis.result import Analysis  # noqa: E402
from comfortkit.runtime.writing import atomic_path  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.axis import Axis
    from matplotlib.figure import Figure
    from matplotlib.image import AxesImage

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


SHEET_TICKS = 5
"""Most tick intervals on a shot sheet's axes (matplotlib's default allows ~9 on a wide axis): each tick is three
lines and a label, redrawn for every shot; five cut a tenth of a sheet's time."""


def few_ticks(*axes: Axis) -> None:
    """At most SHEET_TICKS intervals on each of ``axes`` (matplotlib Axis objects), at round steps."""
    from matplotlib.ticker import MaxNLocator

    for axis in axes:
        axis.set_major_locator(MaxNLocator(nbins=SHEET_TICKS, steps=[1, 2, 2.5, 5, 10]))


def show_picture(image: AxesImage, picture: np.ndarray) -> None:
    """``image`` (an AxesImage made once, reused for every shot) shows ``picture`` pixel for pixel, its axes fitted
    to it."""
    height, width = picture.shape[:2]
    image.set_data(picture)
    image.set_extent((-0.5, width - 0.5, height - 0.5, -0.5))
    image.axes.set_xlim(-0.5, width - 0.5)
    image.axes.set_ylim(height - 0.5, -0.5)


def png_bytes(bgr: np.ndarray) -> bytes:
    """A BGR uint8 picture as PNG: zlib level 1, Paeth filter, run-length strategy. On a 1650x836 shot sheet
    28 ms and 452 KiB, against 47 ms and 491 KiB for level 1's defaults, 60-75 ms through matplotlib's Pillow."""
    import cv2

    options = [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_PAETH]
    ok, data = cv2.imencode(".png", bgr, options + [cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_RLE])
    if not ok:
        raise RuntimeError(f"OpenCV could not encode a {bgr.shape} picture as PNG")
    return data.tobytes()


def save_png(figure: Figure, path: Path) -> Path:
    """``figure`` drawn at its own dpi and written to ``path`` atomically (png_bytes)."""
    import cv2
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = figure.canvas
    assert isinstance(canvas, FigureCanvasAgg)  # pyplot's figures, on the Agg backend chosen above
    canvas.draw()
    data = png_bytes(cv2.cvtColor(np.asarray(canvas.buffer_rgba()), cv2.COLOR_RGBA2BGR))
    with atomic_path(path) as temporary:
        Path(temporary).write_bytes(data)
    return path
