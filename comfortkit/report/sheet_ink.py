"""A shot sheet's per-shot ink drawn straight into its pixels: tick marks, grid lines and their labels, texts and
pictures, on top of the figure matplotlib drew once (report/shot_sheet.py).

matplotlib lays out every tick label and text through its Python text engine (10-25 ms an axis, 50 ms for the
reasons' lines on a 2-core x86_64); here the ticks are matplotlib's own locator's, the marks and grid lines numpy
slices, the texts one Pillow pass in DejaVu Sans (matplotlib's default font, from its own files), the pictures
resized by OpenCV: about a millisecond an axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import cv2
import numpy as np

from comfortkit.render.blending import blend_at
from comfortkit.render.fonts import dejavu_sans
from comfortkit.report.figures import DPI

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from PIL.ImageFont import FreeTypeFont

PX_PER_PT = DPI / 72.0
TICK_PX = round(3.5 * PX_PER_PT)
"""matplotlib's major tick: 3.5 pt long, its label 3.5 pt beyond it, 10 pt high."""
TICK_LABEL_PT = 10.0
SHEET_TICKS = 5
"""Most tick intervals on a shot sheet's axes, at round steps (1, 2, 2.5, 5)."""
PANEL_TITLE_PT = 9.5
"""A sheet panel's title."""
GRID_RGB, GRID_ALPHA = (176, 176, 176), 0.3
"""matplotlib's grid colour (#b0b0b0) at the alpha the sheets use."""


@cache
def font(size_pt: float, bold: bool = False) -> FreeTypeFont:
    """DejaVu Sans at ``size_pt`` on the sheet (loaded once per size)."""
    from PIL import ImageFont

    return ImageFont.truetype(str(dejavu_sans(bold)), max(6, round(size_pt * PX_PER_PT)))


@dataclass(frozen=True)
class PixelBox:
    """An axes' area in the sheet's pixels: columns ``left``..``right``, rows ``top``..``bottom`` (0 at the top)."""

    left: int
    top: int
    right: int
    bottom: int

    @classmethod
    def of(cls, axes: Axes, height_px: int) -> PixelBox:
        box = axes.get_window_extent()
        return cls(round(box.x0), round(height_px - box.y1), round(box.x1), round(height_px - box.y0))

    @property
    def width(self) -> int:
        return self.right - self.left

    @property
    def height(self) -> int:
        return self.bottom - self.top


@dataclass(frozen=True)
class Text:
    """A text to draw: at (x, y) px, ``anchor`` as Pillow's (``la`` left-ascender, ``mt`` middle-top …)."""

    x: float
    y: float
    text: str
    size_pt: float = TICK_LABEL_PT
    anchor: str = "la"
    colour: tuple[int, int, int] = (0, 0, 0)
    bold: bool = False


def nice_ticks(low: float, high: float) -> tuple[np.ndarray, list[str]]:
    """At most SHEET_TICKS intervals at round steps within [low, high] (matplotlib's MaxNLocator), and their labels
    with as many decimals as the step needs and a true minus sign."""
    from matplotlib.ticker import MaxNLocator

    if not (math.isfinite(low) and math.isfinite(high)) or high <= low:
        return np.array([]), []
    values = np.asarray(MaxNLocator(nbins=SHEET_TICKS, steps=[1, 2, 2.5, 5, 10]).tick_values(low, high), float)
    span = high - low
    values = values[(values >= low - 1e-9 * span) & (values <= high + 1e-9 * span)]
    step = float(np.diff(values).min()) if len(values) > 1 else 1.0
    decimals = max(0, -math.floor(math.log10(step) + 1e-9)) + (
        1 if round(step / 10 ** math.floor(math.log10(step)), 3) == 2.5 else 0
    )
    labels = [f"{0.0 if abs(v) < step * 1e-6 else v:.{decimals}f}".replace("-", "\u2212") for v in values]
    return values, labels


def _blend(pixels: np.ndarray, rgb: tuple[int, int, int], alpha: float) -> None:
    pixels[..., :3] = (pixels[..., :3] * (1 - alpha) + np.array(rgb) * alpha + 0.5).astype(np.uint8)


def x_ticks(
    buffer: np.ndarray, box: PixelBox, low: float, high: float, grid: bool = False, labels: bool = True
) -> list[Text]:
    """Tick marks under ``box`` for the data range low..high (and grid lines across it); their labels."""
    values, names = nice_ticks(low, high)
    texts = []
    for value, name in zip(values, names, strict=True):
        column = round(box.left + (value - low) / (high - low) * (box.width - 1))
        if grid:
            _blend(buffer[box.top : box.bottom, column : column + 1], GRID_RGB, GRID_ALPHA)
        buffer[box.bottom : box.bottom + TICK_PX, column : column + 1, :3] = 0
        if labels:
            texts.append(Text(column, box.bottom + 2 * TICK_PX, name, anchor="mt"))
    return texts


def y_ticks(
    buffer: np.ndarray, box: PixelBox, low: float, high: float, grid: bool = False, right: bool = False
) -> list[Text]:
    """Tick marks left of ``box`` (right of it with ``right``) for the data range low..high, bottom to top."""
    values, names = nice_ticks(low, high)
    texts = []
    for value, name in zip(values, names, strict=True):
        row = round(box.bottom - 1 - (value - low) / (high - low) * (box.height - 1))
        if grid:
            _blend(buffer[row : row + 1, box.left : box.right], GRID_RGB, GRID_ALPHA)
        if right:
            buffer[row : row + 1, box.right : box.right + TICK_PX, :3] = 0
            texts.append(Text(box.right + 2 * TICK_PX, row, name, anchor="lm"))
        else:
            buffer[row : row + 1, box.left - TICK_PX : box.left, :3] = 0
            texts.append(Text(box.left - 2 * TICK_PX, row, name, anchor="rm"))
    return texts


def draw_texts(rgb: np.ndarray, texts: list[Text]) -> np.ndarray:
    """``rgb`` (H x W x 3 uint8) with ``texts`` drawn on it, in place: each line's coverage rendered by Pillow once
    (sheets repeat their tick labels and reasons) and blended in its colour."""
    for text in texts:
        lines = text.text.split("\n")
        step = round(1.25 * text.size_pt * PX_PER_PT)
        above = {"m": (len(lines) - 1) / 2, "s": len(lines) - 1, "d": len(lines) - 1}.get(text.anchor[1], 0)
        first_y = text.y - step * above  # a text anchored at its middle or bottom grows upwards
        for number, line in enumerate(lines):
            if line:
                _blend_text(rgb, text.x, first_y + number * step, line, text)
    return rgb


@cache
def _coverage(line: str, size_pt: float, bold: bool, anchor: str) -> tuple[np.ndarray, int, int]:
    """A line's coverage (0..1 float32) and its top-left corner relative to the anchor point."""
    from PIL import Image, ImageDraw

    face = font(size_pt, bold)
    left, top, right, bottom = (int(v) for v in face.getbbox(line, anchor=anchor))
    image = Image.new("L", (max(1, right - left), max(1, bottom - top)), 0)
    ImageDraw.Draw(image).text((-left, -top), line, font=face, fill=255, anchor=anchor)
    return np.asarray(image, dtype=np.float32)[..., None] / 255.0, left, top


def _blend_text(rgb: np.ndarray, x: float, y: float, line: str, text: Text) -> None:
    coverage, left, top = _coverage(line, text.size_pt, text.bold, text.anchor)
    blend_at(rgb, np.array(text.colour, np.float32), coverage, round(x) + left, round(y) + top)


def fitted(box: PixelBox, width: int, height: int) -> PixelBox:
    """The largest area of ``width`` : ``height`` in ``box``, at its left and bottom (a picture shown at its own
    aspect, its title just above it)."""
    scale = min(box.width / width, box.height / height)
    w, h = max(1, round(width * scale)), max(1, round(height * scale))
    left, top = box.left, box.bottom - h
    return PixelBox(left, top, left + w, top + h)


def put_picture(buffer: np.ndarray, area: PixelBox, rgb: np.ndarray, interpolation: int = cv2.INTER_LINEAR) -> None:
    """``rgb`` resized into ``area`` of the RGBA ``buffer``."""
    buffer[area.top : area.bottom, area.left : area.right, :3] = cv2.resize(
        rgb, (area.width, area.height), interpolation=interpolation
    )


def panel_title(left: float, top: float, text: str, gap_in: float = 0.42) -> Text:
    """A panel's title, its baseline ``gap_in`` inches above ``top`` (px): above the panel's legend by default."""
    return Text(left, top - gap_in * DPI, text, PANEL_TITLE_PT, "ls")


def legend_above(axes: Axes, columns: int, column_spacing: float = 2.0) -> None:
    """The panel's legend above it, out of the way of the data (drawn once, with the sheet's fixed part)."""
    axes.legend(
        loc="lower left",
        bbox_to_anchor=(0.0, 1.0),
        ncol=columns,
        fontsize=7,
        frameon=False,
        borderaxespad=0.2,
        handlelength=1.6,
        columnspacing=column_spacing,
    )


def draw_artists(axes: Axes, artists: list[Artist]) -> None:
    """The visible ``artists`` of ``axes`` drawn alone onto the restored sheet (matplotlib's ``draw_artist``)."""
    for artist in artists:
        if artist.get_visible():
            axes.draw_artist(artist)


def time_plot(
    buffer: np.ndarray,
    axes: Axes,
    box: PixelBox,
    start_s: float,
    end_s: float,
    values: np.ndarray,
    artists: list[Artist],
) -> list[Text]:
    """A panel over a shot's time: the x axis its start..end (s), the y axis the finite ``values`` with 8 % room,
    ticks and grid lines, then its ``artists``; the tick labels."""
    finite = values[np.isfinite(values)]
    pad = 0.08 * (float(finite.max() - finite.min()) or 1.0)
    low, high = float(finite.min()) - pad, float(finite.max()) + pad
    axes.set_xlim(start_s, end_s)
    axes.set_ylim(low, high)
    texts = x_ticks(buffer, box, start_s, end_s, grid=True) + y_ticks(buffer, box, low, high, grid=True)
    draw_artists(axes, artists)
    return texts
