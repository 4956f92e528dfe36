"""Stereo clips with exact signed ground truth, rendered from a real left view and its disparity.

The right view is re-rendered from the left image and a dense disparity map (unknown pixels
filled from the background, matchers/fill.py), so that map *is* the truth of the clip, for any ZDP shift Δ:
``d' = d - Δ``. Used by ``comfort analyze --sample``, the tests and the benchmarks.
"""

from __future__ import annotations

import math
from dataclasses import replace
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import av
import cv2
import numpy as np

from comfortkit.comfort.frame_stats import FRONT_THRESHOLD_PX, WINDOW_EDGE_BAND_PCT
from comfortkit.constants import BEHIND_THRESHOLD_PX
from comfortkit.disparity import right_view_columns
from comfortkit.groundtruth.shot_spec import EyeDefects, FrameTruth, GeneratedClip, Grade, Pan, ShotSpec
from comfortkit.io.layout import LAYOUTS, Layout
from comfortkit.io.pairs import StereoPair, load_shared_pair
from comfortkit.matchers.fill import fill_from_background
from comfortkit.runtime.writing import atomic_path

if TYPE_CHECKING:
    from fractions import Fraction

__all__ = [
    "SAMPLE_SHOTS",
    "EyeDefects",
    "FrameTruth",
    "GeneratedClip",
    "Grade",
    "Pan",
    "ShotSpec",
    "generate_clip",
    "render_right_view",
    "shipped_pair",
]
"""The clips' API; the specs are defined in shot_spec.py."""

DISOCCLUSIONS = ("repeat", "mirror")


def render_right_view(left: np.ndarray, disparity_px: np.ndarray, disocclusion: str = "repeat") -> np.ndarray:
    """The right view of a scene seen as ``left`` with dense disparity ``d`` (px, on the left view).

    Disparity is splatted to the right view at ``x_R = x_L - d`` (nearest surface wins). Holes
    (disoccluded background, seen by the right eye only) take the background's disparity and
    sample the left view there, which repeats the foreground's edge (``repeat``); with ``mirror``
    holes inside the frame show the background mirrored about the hole's background edge, as a
    real right eye sees more background there (eye-order QC needs that). The right view samples
    the left at ``x_R + d_R``.
    """
    if disocclusion not in DISOCCLUSIONS:
        raise ValueError(f"disocclusion must be one of {DISOCCLUSIONS}, not {disocclusion!r}")
    height, width = disparity_px.shape
    target, inside = right_view_columns(disparity_px)
    rows = np.broadcast_to(np.arange(height)[:, None], (height, width))
    right_disparity = np.full((height, width), -np.inf, dtype=np.float32)
    np.maximum.at(right_disparity, (rows[inside], target[inside]), disparity_px[inside])
    known = np.isfinite(right_disparity)
    right_disparity = fill_from_background(right_disparity, known)
    source_x = np.broadcast_to(np.arange(width, dtype=np.float32)[None, :], (height, width)).copy()
    if disocclusion == "mirror" and not known.all() and known.any():
        columns = np.arange(width)[None, :]
        previous = np.maximum.accumulate(np.where(known, columns, -1), axis=1)
        following = np.minimum.accumulate(np.where(known, columns, width)[:, ::-1], axis=1)[:, ::-1]
        d_previous = np.take_along_axis(right_disparity, np.clip(previous, 0, width - 1), axis=1)
        d_following = np.take_along_axis(right_disparity, np.clip(following, 0, width - 1), axis=1)
        interior = (previous >= 0) & (following < width)  # holes at the frame edges are not disocclusions
        background_right = d_following <= d_previous
        mirrored = np.where(background_right, 2 * following - 1 - columns, 2 * previous + 1 - columns)
        mirrored = np.clip(
            mirrored, np.where(background_right, following, 0), np.where(background_right, width - 1, previous)
        )
        mirrored = np.clip(mirrored, 0, width - 1)
        source_x = np.where(known | ~interior, source_x, mirrored).astype(np.float32)
    map_x = (source_x + np.take_along_axis(right_disparity, np.rint(source_x).astype(np.int64), axis=1)).astype(
        np.float32
    )
    map_y = np.broadcast_to(np.arange(height, dtype=np.float32)[:, None], (height, width)).astype(np.float32)
    return cv2.remap(left, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def _fit_canvas(pair: StereoPair, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """The left view and dense disparity scaled to cover width x height, then centre-cropped."""
    scale = max(width / pair.left.shape[1], height / pair.left.shape[0])
    size = (int(math.ceil(pair.left.shape[1] * scale)), int(math.ceil(pair.left.shape[0] * scale)))
    left = cv2.resize(pair.left, size, interpolation=cv2.INTER_CUBIC)
    if pair.disparity_px is None:  # the shipped pairs have it; a pair given in ``pairs`` may not
        raise ValueError(f"pair '{pair.name}' has no ground-truth disparity to render a clip from")
    disparity = cv2.resize(
        fill_from_background(pair.disparity_px, np.isfinite(pair.disparity_px)), size, interpolation=cv2.INTER_NEAREST
    ) * np.float32(scale)
    x0, y0 = (size[0] - width) // 2, (size[1] - height) // 2
    return left[y0 : y0 + height, x0 : x0 + width], disparity[y0 : y0 + height, x0 : x0 + width]


def shipped_pair(name: str) -> StereoPair:
    """One of the Middlebury pairs shipped in the package (tsukuba, venus, teddy)."""
    folder = resources.files("comfortkit") / "data" / "pairs" / name
    with resources.as_file(folder) as path:
        return load_shared_pair(Path(path))


def generate_clip(
    path: str | Path,
    shots: list[ShotSpec],
    eye_width_px: int = 960,
    eye_height_px: int = 540,
    layout: str = "hsbs",
    fps: float = 24.0,
    crf: int = 16,
    pairs: dict[str, StereoPair] | None = None,
    grain_sigma: float = 0.0,
    grain_seed: int | None = None,
    disocclusion: str = "repeat",
    timecode: str | None = None,
    keyframe_interval: int | None = None,
) -> GeneratedClip:
    """Write an H.264 stereo clip of the given shots and return its exact ground truth.

    Within a shot Δ moves linearly from ``start_shift_px`` to ``end_shift_px``; a ``Pan`` moves the
    camera over a larger canvas; ``defects`` then act on the right eye and ``grade`` on both.
    ``pairs`` maps names to pairs with ground truth; by default the shipped Middlebury pairs are
    used. ``grain_sigma`` (8-bit levels) adds fresh Gaussian grain to every frame, as film grain
    makes real footage costlier to code and decode, drawn from OpenCV's random generator: ``grain_seed`` seeds it
    first (0: the state a fresh process starts in), so a clip's grain does not depend on what drew from it before;
    None goes on from its current state. ``disocclusion``: see ``render_right_view``.
    Depth truth is that of the aligned right eye. ``timecode`` (HH:MM:SS:FF) is written as the start
    timecode (a QuickTime tmcd track in .mp4/.mov, a tag in .mkv). ``keyframe_interval`` (frames)
    puts a keyframe exactly every so many frames (and nowhere else), else x264 places them.
    """
    packing = LAYOUTS[layout]
    if grain_seed is not None:
        cv2.setRNGSeed(grain_seed)
    truth: list[FrameTruth] = []
    cut_frames: list[int] = []
    path = Path(path)
    with atomic_path(path) as temporary:
        with av.open(str(temporary), "w") as container:
            stream_w, stream_h = packing.frame_size(eye_width_px, eye_height_px)
            stream = container.add_stream("libx264", rate=_rational_fps(fps))
            stream.width, stream.height, stream.pix_fmt = stream_w, stream_h, "yuv420p"
            stream.options = {"crf": str(crf), "preset": "veryfast"}
            if keyframe_interval:
                stream.options = {
                    **stream.options,
                    "x264-params": f"keyint={keyframe_interval}:min-keyint={keyframe_interval}:scenecut=0",
                }
            if timecode:
                stream.metadata["timecode"] = timecode
            frame_index = 0
            for shot_number, spec in enumerate(shots, start=1):
                if shot_number > 1:
                    cut_frames.append(frame_index)
                pair = (pairs or {}).get(spec.pair) or shipped_pair(spec.pair)
                margin_x, margin_y = spec.pan.margin_px(spec.frames) if spec.pan else (0, 0)
                left_canvas, disparity = _fit_canvas(pair, eye_width_px + 2 * margin_x, eye_height_px + 2 * margin_y)
                end_shift = spec.start_shift_px if spec.end_shift_px is None else spec.end_shift_px
                rendered, packed, shot_truth, first_packed = None, None, None, None
                for i in range(spec.frames):
                    shift = spec.start_shift_px + (end_shift - spec.start_shift_px) * (i / max(1, spec.frames - 1))
                    if rendered is None or rendered[0] != shift:
                        shifted = disparity - np.float32(shift)
                        right_canvas = render_right_view(left_canvas, shifted, disocclusion)
                    left_at = spec.pan.offset_px(i, spec.frames) if spec.pan else (0.0, 0.0)
                    right_at = (
                        spec.pan.offset_px(i - spec.defects.delay_frames, spec.frames) if spec.pan else (0.0, 0.0)
                    )
                    zoom = spec.pan.scale_at(i, spec.frames) if spec.pan else 1.0
                    right_zoom = spec.pan.scale_at(i - spec.defects.delay_frames, spec.frames) if spec.pan else 1.0
                    view = (shift, left_at, right_at, zoom, right_zoom)
                    if view != rendered:  # a still shot is rendered once
                        origin = (margin_x, margin_y)
                        left = _crop(left_canvas, origin, left_at, eye_width_px, eye_height_px, zoom)
                        right = _apply_defects(
                            _crop(right_canvas, origin, right_at, eye_width_px, eye_height_px, right_zoom),
                            spec.defects,
                        )
                        if spec.grade:
                            left, right = _graded(left, spec.grade), _graded(right, spec.grade)
                        packed = _pack(left, right, packing, stream_w, stream_h)
                        if zoom == 1.0:
                            x0, y0 = margin_x + int(round(left_at[0])), margin_y + int(round(left_at[1]))
                            seen = shifted[y0 : y0 + eye_height_px, x0 : x0 + eye_width_px]
                        else:
                            seen = _crop(shifted, origin, left_at, eye_width_px, eye_height_px, zoom) * np.float32(zoom)
                        shot_truth = _frame_truth(frame_index, shot_number, seen, eye_width_px)
                        rendered = view
                    # made at the shot's first frame (rendered starts as None)
                    assert shot_truth is not None and packed is not None
                    truth.append(replace(shot_truth, frame=frame_index))
                    packed_frame = _with_grain(packed, grain_sigma) if grain_sigma > 0 else packed
                    first_packed = packed_frame if first_packed is None else first_packed
                    packed_frame = _eye_faults(packed_frame, first_packed, packing, spec.defects)
                    for packet in stream.encode(av.VideoFrame.from_ndarray(packed_frame, format="rgb24")):
                        container.mux(packet)
                    frame_index += 1
            for packet in stream.encode():
                container.mux(packet)
    return GeneratedClip(path, eye_width_px, eye_height_px, fps, cut_frames, truth)


def _crop(
    canvas: np.ndarray,
    origin: tuple[int, int],
    offset: tuple[float, float],
    width: int,
    height: int,
    scale: float = 1.0,
) -> np.ndarray:
    """The eye's window of ``canvas`` at ``origin + offset``, magnified ``scale`` x about its centre (sub-pixel:
    bicubic)."""
    x, y = origin[0] + offset[0], origin[1] + offset[1]
    if x == int(x) and y == int(y) and scale == 1.0:
        return np.ascontiguousarray(canvas[int(y) : int(y) + height, int(x) : int(x) + width])
    cx, cy = (width - 1) / 2, (height - 1) / 2
    matrix = np.array([[1 / scale, 0, x + cx - cx / scale], [0, 1 / scale, y + cy - cy / scale]], dtype=np.float32)
    return cv2.warpAffine(
        canvas, matrix, (width, height), flags=cv2.INTER_CUBIC | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REFLECT
    )


def _apply_defects(right: np.ndarray, defects: EyeDefects) -> np.ndarray:
    """The right eye with the rig errors of ``defects``: one geometric warp, gain in linear light, blur."""
    if defects.warps:
        right = _warped(right, defects)
    if defects.gain_rgb != (1.0, 1.0, 1.0):
        import colour

        linear = colour.models.eotf_sRGB(right.astype(np.float64) / 255.0) * np.asarray(defects.gain_rgb)
        right = np.clip(np.rint(colour.models.eotf_inverse_sRGB(np.clip(linear, 0, 1)) * 255.0), 0, 255).astype(
            np.uint8
        )
    if defects.blur_sigma_px > 0:
        right = cv2.GaussianBlur(right, (0, 0), defects.blur_sigma_px)
    return right


def _warped(image: np.ndarray, defects: EyeDefects) -> np.ndarray:
    """``image`` shown through EyeDefects' model: each output pixel looks up the aligned view (inverse map)."""
    height, width = image.shape[:2]
    cx, cy = (width - 1) / 2, (height - 1) / 2
    x, y = np.meshgrid(np.arange(width, dtype=np.float64) - cx, np.arange(height, dtype=np.float64) - cy)
    y = y - defects.vertical_px - defects.keystone_px * (x / (width / 2)) * (y / (height / 2))
    theta, magnification = math.radians(defects.roll_deg), 1.0 + defects.scale_pct / 100.0
    # Forward (display CCW by theta, y down): X' = m(cos X + sin Y), Y' = m(-sin X + cos Y); inverse below.
    source_x = (math.cos(theta) * x - math.sin(theta) * y) / magnification + cx
    source_y = (math.sin(theta) * x + math.cos(theta) * y) / magnification + cy
    return cv2.remap(
        image,
        source_x.astype(np.float32),
        source_y.astype(np.float32),
        cv2.INTER_LANCZOS4,
        borderMode=cv2.BORDER_REFLECT,
    )


def _graded(image: np.ndarray, grade: Grade) -> np.ndarray:
    grey = image.astype(np.float32).mean(axis=2, keepdims=True)
    graded = (grey + grade.saturation * (image - grey)) * grade.gain + grade.lift
    return np.clip(np.rint(graded), 0, 255).astype(np.uint8)


def _eye_faults(packed: np.ndarray, first_packed: np.ndarray, packing: Layout, defects: EyeDefects) -> np.ndarray:
    """Faults of the stored eyes: swapped, or a right eye identical to the left, frozen or black."""
    left, right = packing.split(packed)
    if defects.not_3d == "identical":
        right = left
    elif defects.not_3d == "frozen":
        right = packing.split(first_packed)[1]
    elif defects.not_3d == "black":
        right = np.zeros_like(right)
    elif defects.not_3d is not None:
        raise ValueError(f"unknown not_3d fault '{defects.not_3d}' (identical, frozen or black)")
    if defects.swapped:
        left, right = right, left
    if defects.not_3d is None and not defects.swapped:
        return packed
    return np.ascontiguousarray(packing.pack(left, right))


def _rational_fps(fps: float) -> Fraction:
    from fractions import Fraction

    return Fraction(fps).limit_denominator(1001)


def _pack(left: np.ndarray, right: np.ndarray, packing: Layout, width: int, height: int) -> np.ndarray:
    eye_size = packing.stored_eye_size(width, height)
    if (left.shape[1], left.shape[0]) != eye_size:
        left = cv2.resize(left, eye_size, interpolation=cv2.INTER_AREA)
        right = cv2.resize(right, eye_size, interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(packing.pack(left, right))


def _with_grain(image: np.ndarray, sigma: float) -> np.ndarray:
    noise = np.empty(image.shape, dtype=np.int16)
    channels = image.shape[2] if image.ndim == 3 else 1
    cv2.randn(noise, (0.0,) * channels, (sigma,) * channels)  # type: ignore[call-overload]  # stubs: no scalars
    return np.clip(image.astype(np.int16) + noise, 0, 255).astype(np.uint8)


def _frame_truth(frame: int, shot: int, disparity_px: np.ndarray, width: int) -> FrameTruth:
    p1, p50, p99 = np.percentile(disparity_px, [1, 50, 99]) * 100.0 / width
    band = max(1, int(round(width * WINDOW_EDGE_BAND_PCT / 100.0)))
    return FrameTruth(
        frame,
        shot,
        float(p1),
        float(p50),
        float(p99),
        float((disparity_px < BEHIND_THRESHOLD_PX).mean()),
        float((disparity_px[:, :band] > FRONT_THRESHOLD_PX).mean()),
        float((disparity_px[:, -band:] > FRONT_THRESHOLD_PX).mean()),
    )


SAMPLE_SHOTS = [
    ShotSpec("tsukuba", 48, 22.0, 22.0),
    ShotSpec("venus", 48, 30.0, 50.0),
    ShotSpec("teddy", 48, 40.0, 40.0),
]
"""The ``--sample`` clip: a comfortable shot, a shot drifting behind the screen, and teddy's deep range."""
