"""Subtitles burned into both eyes at their depth: each cue's text drawn once (white, black outline, DejaVu Sans,
the free font matplotlib ships) and laid over the left eye at +d/2 and the right at -d/2 of its box (px, sub-pixel
by bilinear resampling), so the text's disparity is the cue's d = x_L - x_R. Drawn on the views as stored (a
half-SBS view squeezed as it is), before any ZDP shift of a re-render moves text and picture alike."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from comfortkit.render.blending import blend_at
from comfortkit.render.fonts import dejavu_sans

OUTLINE = 1 / 14
"""Outline width as a share of the font size."""


@dataclass(frozen=True)
class BurnCue:
    """A cue to burn in: its frames (film frame numbers), text, box (x, y, w, h in px of the N x H eye), font size
    (px at H) and disparity per frame (px at N, + in front)."""

    frames: np.ndarray
    text: str
    box_px: tuple[int, int, int, int]
    font_px: int
    disparity_px: np.ndarray


class SubtitleBurn:
    """Lays the cues over the stored views of each frame (``views``), for views ``stored_size`` (w, h) px of an eye
    N x H (``eye_size``)."""

    def __init__(self, cues: list[BurnCue], eye_size: tuple[int, int], stored_size: tuple[int, int]) -> None:
        self.scale = (stored_size[0] / eye_size[0], stored_size[1] / eye_size[1])
        self.on_frame: dict[int, list[tuple[int, int]]] = {}
        self.patches = [self._patch(cue) for cue in cues]
        self.cues = cues
        for index, cue in enumerate(cues):
            for position, frame in enumerate(cue.frames.tolist()):
                self.on_frame.setdefault(frame, []).append((index, position))

    def views(self, index: int, left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The frame's views with its cues laid over them (in place)."""
        for cue_index, position in self.on_frame.get(index, ()):
            cue, patch = self.cues[cue_index], self.patches[cue_index]
            half = float(cue.disparity_px[position]) / 2 * self.scale[0]
            x, y, w, h = cue.box_px
            centre_x = (x + w / 2) * self.scale[0] - patch.shape[1] / 2
            top = (y + h / 2) * self.scale[1] - patch.shape[0] / 2
            _lay(left, patch, centre_x + half, top)
            _lay(right, patch, centre_x - half, top)
        return left, right

    def _patch(self, cue: BurnCue) -> np.ndarray:
        """The cue's text as a float32 RGBA patch at the stored scale."""
        from PIL import Image, ImageDraw, ImageFont

        font = ImageFont.truetype(str(dejavu_sans()), max(8, cue.font_px))
        outline = max(1, int(round(cue.font_px * OUTLINE)))
        probe = ImageDraw.Draw(Image.new("RGBA", (1, 1)))
        x0, y0, x1, y1 = probe.multiline_textbbox((0, 0), cue.text, font=font, stroke_width=outline, align="center")
        image = Image.new("RGBA", (int(x1 - x0) + 4, int(y1 - y0) + 4), (0, 0, 0, 0))
        ImageDraw.Draw(image).multiline_text(
            (2 - x0, 2 - y0),
            cue.text,
            font=font,
            fill=(255, 255, 255, 255),
            stroke_width=outline,
            stroke_fill=(0, 0, 0, 255),
            align="center",
        )
        rgba = np.asarray(image, dtype=np.float32) / 255.0
        size = (max(1, round(rgba.shape[1] * self.scale[0])), max(1, round(rgba.shape[0] * self.scale[1])))
        return cv2.resize(rgba, size, interpolation=cv2.INTER_AREA) if size != rgba.shape[1::-1] else rgba


def _lay(view: np.ndarray, patch: np.ndarray, x: float, y: float) -> None:
    """``patch`` (RGBA, 0..1) composited onto ``view`` with its top-left corner at (x, y) px (sub-pixel)."""
    x0, y0 = math.floor(x), math.floor(y)
    moved = cv2.warpAffine(
        patch,
        np.array([[1, 0, x - x0], [0, 1, y - y0]], dtype=np.float32),
        (patch.shape[1] + 1, patch.shape[0] + 1),
        flags=cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=(0, 0, 0, 0),
    )
    peak = 65535.0 if view.dtype == np.uint16 else 255.0
    blend_at(view, moved[..., :3] * np.float32(peak), moved[..., 3:4], x0, y0)
