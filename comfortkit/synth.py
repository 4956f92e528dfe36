"""Stereo clips with exact signed ground truth, rendered from a real left view and its disparity.

The right view is re-rendered from the left image and a dense disparity map (unknown pixels
filled from the background, matchers/fill.py), so that map *is* the truth of the clip, for any ZDP shift Δ:
``d' = d - Δ``. Used by ``comfort analyze --sample``, the tests and the benchmarks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

import av
import cv2
import numpy as np

from comfortkit.comfort.frame_stats import BEHIND_THRESHOLD_PX, FRONT_THRESHOLD_PX, WINDOW_EDGE_BAND_PCT
from comfortkit.io.layout import LAYOUTS
from comfortkit.io.pairs import StereoPair, load_shared_pair
from comfortkit.matchers.fill import fill_from_background
from comfortkit.writing import atomic_path



def render_right_view(left: np.ndarray, disparity_px: np.ndarray) -> np.ndarray:
    """The right view of a scene seen as ``left`` with dense disparity ``d`` (px, on the left view).

    Disparity is splatted to the right view at ``x_R = x_L - d`` (nearest surface wins), holes
    are filled from the background, and the right view samples the left at ``x_R + d_R``.
    """
    height, width = disparity_px.shape
    target = np.rint(np.arange(width)[None, :] - disparity_px).astype(np.int64)
    inside = (target >= 0) & (target < width)
    rows = np.broadcast_to(np.arange(height)[:, None], (height, width))
    right_disparity = np.full((height, width), -np.inf, dtype=np.float32)
    np.maximum.at(right_disparity, (rows[inside], target[inside]), disparity_px[inside])
    right_disparity = fill_from_background(right_disparity, np.isfinite(right_disparity))
    map_x = (np.arange(width, dtype=np.float32)[None, :] + right_disparity).astype(np.float32)
    map_y = np.broadcast_to(np.arange(height, dtype=np.float32)[:, None], (height, width)).astype(np.float32)
    return cv2.remap(left, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


@dataclass(frozen=True)
class ShotSpec:
    """A shot of a generated clip: a pair, its length and the ZDP shift Δ (px at the eye width) at its start and end."""

    pair: str
    frames: int
    start_shift_px: float
    end_shift_px: float | None = None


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


def _fit_canvas(pair: StereoPair, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """The left view and dense disparity scaled to cover width x height, then centre-cropped."""
    scale = max(width / pair.left.shape[1], height / pair.left.shape[0])
    size = (int(math.ceil(pair.left.shape[1] * scale)), int(math.ceil(pair.left.shape[0] * scale)))
    left = cv2.resize(pair.left, size, interpolation=cv2.INTER_CUBIC)
    disparity = cv2.resize(fill_from_background(pair.disparity_px, np.isfinite(pair.disparity_px)), size, interpolation=cv2.INTER_NEAREST) * np.float32(scale)
    x0, y0 = (size[0] - width) // 2, (size[1] - height) // 2
    return left[y0 : y0 + height, x0 : x0 + width], disparity[y0 : y0 + height, x0 : x0 + width]


def shipped_pair(name: str) -> StereoPair:
    """One of the Middlebury pairs shipped in the package (tsukuba, venus, teddy)."""
    folder = resources.files("comfortkit") / "data" / "pairs" / name
    with resources.as_file(folder) as path:
        return load_shared_pair(Path(path))


def generate_clip(path: str | Path, shots: list[ShotSpec], eye_width_px: int = 960, eye_height_px: int = 540,
                  layout: str = "hsbs", fps: float = 24.0, crf: int = 16, pairs: dict[str, StereoPair] | None = None,
                  grain_sigma: float = 0.0, timecode: str | None = None) -> GeneratedClip:
    """Write an H.264 stereo clip of the given shots and return its exact ground truth.

    Within a shot Δ moves linearly from ``start_shift_px`` to ``end_shift_px``. ``pairs`` maps
    names to pairs with ground truth; by default the shipped Middlebury pairs are used.
    ``grain_sigma`` (8-bit levels) adds fresh Gaussian grain to every frame, as film grain makes
    real footage costlier to code and decode. ``timecode`` (HH:MM:SS:FF) is written as the start timecode
    (a QuickTime tmcd track in .mp4/.mov, a tag in .mkv).
    """
    packing = LAYOUTS[layout]
    truth: list[FrameTruth] = []
    cut_frames: list[int] = []
    path = Path(path)
    with atomic_path(path) as temporary:
        with av.open(str(temporary), "w") as container:
            stream_w, stream_h = packing.frame_size(eye_width_px, eye_height_px)
            stream = container.add_stream("libx264", rate=_rational_fps(fps))
            stream.width, stream.height, stream.pix_fmt = stream_w, stream_h, "yuv420p"
            stream.options = {"crf": str(crf), "preset": "veryfast"}
            if timecode:
                stream.metadata["timecode"] = timecode
            frame_index = 0
            for shot_number, spec in enumerate(shots, start=1):
                if shot_number > 1:
                    cut_frames.append(frame_index)
                pair = (pairs or {}).get(spec.pair) or shipped_pair(spec.pair)
                left, disparity = _fit_canvas(pair, eye_width_px, eye_height_px)
                end_shift = spec.start_shift_px if spec.end_shift_px is None else spec.end_shift_px
                rendered_shift, packed, shot_truth = None, None, None
                for i in range(spec.frames):
                    shift = spec.start_shift_px + (end_shift - spec.start_shift_px) * (i / max(1, spec.frames - 1))
                    if shift != rendered_shift:  # a still shot is rendered once
                        shifted = disparity - np.float32(shift)
                        packed = _pack(left, render_right_view(left, shifted), packing, stream_w, stream_h)
                        shot_truth = _frame_truth(frame_index, shot_number, shifted, eye_width_px)
                        rendered_shift = shift
                    truth.append(replace(shot_truth, frame=frame_index))
                    packed_frame = _with_grain(packed, grain_sigma) if grain_sigma > 0 else packed
                    for packet in stream.encode(av.VideoFrame.from_ndarray(packed_frame, format="rgb24")):
                        container.mux(packet)
                    frame_index += 1
            for packet in stream.encode():
                container.mux(packet)
    return GeneratedClip(path, eye_width_px, eye_height_px, fps, cut_frames, truth)


def _rational_fps(fps: float):
    from fractions import Fraction

    return Fraction(fps).limit_denominator(1001)


def _pack(left: np.ndarray, right: np.ndarray, packing, width: int, height: int) -> np.ndarray:
    eye_size = packing.stored_eye_size(width, height)
    if (left.shape[1], left.shape[0]) != eye_size:
        left = cv2.resize(left, eye_size, interpolation=cv2.INTER_AREA)
        right = cv2.resize(right, eye_size, interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(packing.pack(left, right))


def _with_grain(image: np.ndarray, sigma: float) -> np.ndarray:
    noise = np.empty(image.shape, dtype=np.int16)
    channels = image.shape[2] if image.ndim == 3 else 1
    cv2.randn(noise, (0.0,) * channels, (sigma,) * channels)
    return np.clip(image.astype(np.int16) + noise, 0, 255).astype(np.uint8)


def _frame_truth(frame: int, shot: int, disparity_px: np.ndarray, width: int) -> FrameTruth:
    p1, p50, p99 = np.percentile(disparity_px, [1, 50, 99]) * 100.0 / width
    band = max(1, int(round(width * WINDOW_EDGE_BAND_PCT / 100.0)))
    return FrameTruth(frame, shot, float(p1), float(p50), float(p99), float((disparity_px < BEHIND_THRESHOLD_PX).mean()),
                      float((disparity_px[:, :band] > FRONT_THRESHOLD_PX).mean()),
                      float((disparity_px[:, -band:] > FRONT_THRESHOLD_PX).mean()))


SAMPLE_SHOTS = [
    ShotSpec("tsukuba", 48, 22.0, 22.0),
    ShotSpec("venus", 48, 30.0, 50.0),
    ShotSpec("teddy", 48, 40.0, 40.0),
]
"""The ``--sample`` clip: a comfortable shot, a shot drifting behind the screen, and teddy's deep range."""
