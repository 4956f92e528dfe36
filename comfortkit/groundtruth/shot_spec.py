"""What a generated clip is made of (shots, the right eye's defects, the camera's pan, a grade) and what it returns
(the file and every frame's exact depth truth)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class EyeDefects:
    """Rig and grading errors of the right eye relative to the left, with exact values (QC ground truth).

    Geometry (px at the eye height H, about the frame centre): the right eye shows the aligned
    view warped by ``y_R - cy = (1 + scale_pct/100) * (sin(-roll) (x0 - cx) + cos(roll) (y0 - cy))
    + vertical_px + keystone * X * Y`` (and the matching x), where roll is counter-clockwise as
    displayed, X = (x - cx)/(W/2) and Y = (y - cy)/(H/2): ``keystone`` is the extra vertical offset
    at the bottom-right corner (px). ``gain_rgb``: per-channel gain in linear light (sRGB decoded).
    ``blur_sigma_px``: Gaussian blur of the right eye. ``swapped``: the right eye is stored first.
    ``not_3d``: "identical" (right = left), "frozen" (the right eye repeats the shot's first
    frame) or "black". ``delay_frames``: the right eye shows the camera ``delay_frames`` later
    (sub-frame allowed; needs a ``Pan``).
    """

    vertical_px: float = 0.0
    roll_deg: float = 0.0
    scale_pct: float = 0.0
    keystone_px: float = 0.0
    gain_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    blur_sigma_px: float = 0.0
    swapped: bool = False
    not_3d: str | None = None
    delay_frames: float = 0.0

    @property
    def warps(self) -> bool:
        return any((self.vertical_px, self.roll_deg, self.scale_pct, self.keystone_px))


JITTER_PERIODS_FRAMES = (5.3, 8.9, 14.1)
"""Periods of the three sines a hand-held shake sums per axis (incommensurate, so it never repeats in a shot)."""


@dataclass(frozen=True)
class Pan:
    """A camera move over the scene (px at the eye size): a steady horizontal pan plus a vertical
    sway ``vertical_px * sin(2 pi t / period_frames)`` (vertical motion that changes speed, so an eye
    delay shows); optionally a hand-held shake of up to ``jitter_px`` on each axis (three sines of
    JITTER_PERIODS_FRAMES with phases drawn from ``seed``) and a zoom by ``zoom_pct`` over the shot
    (about the eye's centre; disparity scales with it)."""

    horizontal_px_per_frame: float = 2.0
    vertical_px: float = 12.0
    period_frames: float = 40.0
    jitter_px: float = 0.0
    zoom_pct: float = 0.0
    seed: int = 0

    def offset_px(self, t_frames: float, frames: int) -> tuple[float, float]:
        """Camera offset (x, y) at time ``t_frames``, centred over the shot."""
        x = self.horizontal_px_per_frame * (t_frames - (frames - 1) / 2)
        y = self.vertical_px * math.sin(2 * math.pi * t_frames / self.period_frames) if self.vertical_px else 0.0
        if self.jitter_px:
            phases = np.random.default_rng(self.seed).uniform(0, 2 * math.pi, (2, len(JITTER_PERIODS_FRAMES)))
            shake = [
                sum(math.sin(2 * math.pi * t_frames / p + f) for p, f in zip(JITTER_PERIODS_FRAMES, axis))
                for axis in phases
            ]
            x += self.jitter_px * shake[0] / len(JITTER_PERIODS_FRAMES)
            y += self.jitter_px * shake[1] / len(JITTER_PERIODS_FRAMES)
        return x, y

    def scale_at(self, t_frames: float, frames: int) -> float:
        """Magnification at time ``t_frames`` (1 at the shot's start)."""
        return 1.0 + self.zoom_pct / 100.0 * t_frames / max(1, frames - 1)

    def margin_px(self, frames: int) -> tuple[int, int]:
        return (
            int(math.ceil(abs(self.horizontal_px_per_frame) * (frames + 8) / 2 + abs(self.jitter_px))) + 4,
            int(math.ceil(abs(self.vertical_px) + abs(self.jitter_px))) + 4,
        )


@dataclass(frozen=True)
class Grade:
    """An honest colour grade, applied identically to both eyes: gain, lift and saturation in gamma space."""

    gain: float = 1.08
    lift: float = 6.0
    saturation: float = 0.85


@dataclass(frozen=True)
class ShotSpec:
    """A shot of a generated clip: a pair, its length and the ZDP shift Δ (px at the eye width) at its start and end.

    ``defects`` (the right eye's errors), ``pan`` (a camera move) and ``grade`` are optional.
    """

    pair: str
    frames: int
    start_shift_px: float
    end_shift_px: float | None = None
    defects: EyeDefects = EyeDefects()
    pan: Pan | None = None
    grade: Grade | None = None


@dataclass(frozen=True)
class FrameTruth:
    """Ground truth of one generated frame (disparity in %W of the eye width)."""

    frame: int
    shot: int
    disp_p1_pct: float
    disp_p50_pct: float
    disp_p99_pct: float
    behind_share: float
    window_left_share: float
    window_right_share: float


@dataclass(frozen=True)
class GeneratedClip:
    path: Path
    eye_width_px: int
    eye_height_px: int
    fps: float
    cut_frames: list[int]
    """First frame of every shot after the first (0-based)."""
    truth: list[FrameTruth]
