"""Coded frames to pictures: RGB at a size (FFmpeg's swscale, one pass), 16-bit rounding, a small BGR thumbnail."""

from __future__ import annotations

from collections.abc import Callable

import av
import cv2
import numpy as np


def frame_to_rgb(
    frame: av.VideoFrame, width: int | None = None, height: int | None = None, interpolation: str = "AREA"
) -> np.ndarray:
    """RGB uint8 of a coded frame, scaled by swscale (area filter by default) when a size is given.

    Frames deeper than 8 bits (HEVC Main10, PQ/HLG) go through 16-bit RGB and are rounded to 8 bits
    here: swscale's direct 10-bit to rgb24 path drops about one level in seven (measured: 201 of
    234 green levels survive on a Main10 clip), which is banding the matcher would see.
    """
    deep = is_deep(frame)
    target = "rgb48le" if deep else "rgb24"
    if width is None:
        rgb = frame.to_ndarray(format=target)
    else:
        rgb = frame.reformat(width=width, height=height, format=target, interpolation=interpolation).to_ndarray()
    return rgb48_to_rgb24(rgb) if deep else rgb


def is_deep(frame: av.VideoFrame) -> bool:
    """Whether the frame's samples have more than 8 bits (HEVC Main10, PQ/HLG)."""
    return frame.format.components[0].bits > 8


def rgb48_to_rgb24(rgb: np.ndarray) -> np.ndarray:
    """16-bit RGB rounded to 8 bits (v * 255 / 65535, to nearest)."""
    return ((rgb.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)


def frame_thumbnail_bgr(
    frame: av.VideoFrame, max_width: int, part: Callable[[np.ndarray], np.ndarray] | None = None
) -> np.ndarray:
    """A small BGR picture of a whole coded frame, about ``max_width`` px wide, for cut detection; with ``part``
    (e.g. the first view of a packed frame), that part of it, cut from the small planes before they are converted.

    8-bit 4:2:0 frames are subsampled plane by plane (no scaler: a fraction of a millisecond at
    1080p); other formats go through swscale.
    """
    part = part or (lambda picture: picture)
    if frame.format.name in ("yuv420p", "yuvj420p"):
        step = max(1, round(frame.width / max_width / 2))  # chroma step; luma takes twice it
        luma = _plane(frame, 0)[:: 2 * step, :: 2 * step]
        u, v = _plane(frame, 1)[::step, ::step], _plane(frame, 2)[::step, ::step]
        h, w = min(luma.shape[0], u.shape[0]), min(luma.shape[1], u.shape[1])
        return cv2.cvtColor(np.dstack([part(p[:h, :w]) for p in (luma, u, v)]), cv2.COLOR_YUV2BGR)
    height = max(2, round(frame.height * max_width / frame.width))
    rgb = frame_to_rgb(frame, max_width, height, interpolation="FAST_BILINEAR")
    return cv2.cvtColor(np.ascontiguousarray(part(rgb)), cv2.COLOR_RGB2BGR)


def _plane(frame: av.VideoFrame, index: int) -> np.ndarray:
    plane = frame.planes[index]
    # numpy's stubs name the buffer types frombuffer takes; a VideoPlane is one too (it has __buffer__)
    samples = np.frombuffer(plane, np.uint8)  # type: ignore[call-overload]
    return samples.reshape(plane.height, plane.line_size)[:, : plane.width]
