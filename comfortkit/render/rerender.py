"""Re-rendering a stereo video with its ZDP trajectory: one decode, HIT per frame, packed and anaglyph outputs.

Views are shifted at the size they are written at (a half-SBS output at its stored N/2 width,
the anaglyph at the unsqueezed N x H), never shifted and then rescaled, so Δ stays exact. Input
deeper than 8 bits is shifted as 16-bit RGB into a 10-bit packed output; the anaglyph is 8-bit.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import av
import cv2
import numpy as np

from comfortkit.io.frames import rgb48_to_rgb24
from comfortkit.io.layout import LAYOUTS, Layout
from comfortkit.io.output_settings import EncodeSettings, OutputSettings
from comfortkit.io.source import StereoSource
from comfortkit.io.video import DecodedFrame, DecodeLog
from comfortkit.io.writer import VideoWriter, video_writer
from comfortkit.render.anaglyph import anaglyph
from comfortkit.render.eye_corrections import EyeCorrections
from comfortkit.render.hit import shift_views
from comfortkit.render.subtitle_burn import SubtitleBurn
from comfortkit.runtime.interrupts import check
from comfortkit.runtime.threads import mapped_ahead
from comfortkit.runtime.writing import refuse_input_as_output

RENDER_AHEAD = 2
"""Frames the render thread (convert, shift, anaglyph, convert for the encoder) may be ahead of the main thread
(decode, encode): the two overlap, which keeps both cores busy (benchmarks/results/render_speed.md)."""


@dataclass(frozen=True)
class FramePlan:
    """Per video frame (index = frame number): shift Δ and crop c (px at N), floating-window widths (px at N)."""

    shift_px: np.ndarray
    crop_px: np.ndarray
    window_left_px: np.ndarray
    window_right_px: np.ndarray

    @classmethod
    def unshifted(cls, frame_count: int) -> FramePlan:
        zeros = np.zeros(frame_count)
        return cls(zeros, zeros, zeros, zeros)

    def frame_settings(self, index: int, eye_width_px: int, eye_height_px: int) -> dict:
        """shift_views' keyword arguments for video frame ``index`` (past the plan's end: its last frame)."""
        i = min(index, len(self.shift_px) - 1)
        return dict(
            shift_px=float(self.shift_px[i]),
            eye_width_px=eye_width_px,
            eye_height_px=eye_height_px,
            crop_px=float(self.crop_px[i]),
            window_left_px=float(self.window_left_px[i]),
            window_right_px=float(self.window_right_px[i]),
        )


@dataclass
class RenderResult:
    frames: int = 0
    outputs: list[Path] = field(default_factory=list)
    decode_errors: list[str] = field(default_factory=list)
    missing_frames: list[tuple[int, int]] = field(default_factory=list)


def default_packing(source: StereoSource) -> Layout:
    """What a re-render packs both eyes as unless told: the input's packing, side by side for an input of one view
    per frame (two files, MV-HEVC layers)."""
    return LAYOUTS["sbs"] if source.layout.one_view_per_frame else source.layout


def output_sizes(source: StereoSource, packed_layout: Layout) -> tuple[tuple[int, int], tuple[int, int]]:
    """(packed frame size, anaglyph frame size) in px: the packing of the per-eye N x H, and N x H."""
    n, h = source.eye_width_px, source.eye_height_px
    return packed_layout.frame_size(n, h), (n, h)


def wide_views(
    left: np.ndarray,
    right: np.ndarray,
    packed: tuple[np.ndarray, np.ndarray] | None,
    packed_eye_size: tuple[int, int],
    settings: dict,
) -> tuple[np.ndarray, np.ndarray]:
    """The shifted views at the unsqueezed N x H (for the anaglyph).

    The packed views are reused when they are at N x H (full packing) and, without a crop, when
    they are only squeezed vertically (half top-bottom): the horizontal shift and a vertical
    resize commute, so one shift per frame serves both outputs.
    """
    n, h = settings["eye_width_px"], settings["eye_height_px"]
    if packed is not None and packed_eye_size == (n, h):
        return packed
    if packed is None or packed_eye_size[0] != n or settings["crop_px"]:
        return shift_views(left, right, output_size=(n, h), **settings)
    wide_left, wide_right = (cv2.resize(view, (n, h), interpolation=cv2.INTER_CUBIC) for view in packed)
    return wide_left, wide_right


def rerender(
    source: StereoSource,
    plan: FramePlan,
    packed_path: Path | None,
    packed_layout: Layout,
    anaglyph_path: Path | None,
    anaglyph_method: str,
    encode: EncodeSettings,
    output: OutputSettings = OutputSettings(),
    on_frame: Callable[[int], None] | None = None,
    corrections: EyeCorrections | None = None,
    burn: SubtitleBurn | None = None,
) -> RenderResult:
    """Write the shifted video as ``packed_layout`` and/or as an anaglyph (``FramePlan.unshifted``: re-encode only).

    Frames past the end of ``plan`` (a stream longer than analysed) keep the last frame's shift.
    ``corrections``: the shots' eye corrections (swap, delay, colour, alignment), applied per frame; ``burn``:
    subtitles laid over both eyes at their depth, after the corrections and before the shift.
    """
    for path in (packed_path, anaglyph_path):
        if path is not None:
            refuse_input_as_output(path, source.input_paths, "output folder")
    n, h = source.eye_width_px, source.eye_height_px
    packed_size = output_sizes(source, packed_layout)[0]
    eye_size = packed_layout.stored_eye_size(*packed_size)
    result = RenderResult()
    log = DecodeLog()
    with contextlib.ExitStack() as stack:
        packed_out = anaglyph_out = None
        if packed_path is not None:
            packed_out = stack.enter_context(
                video_writer(
                    packed_path,
                    source.info.path,
                    *packed_size,
                    encode,
                    output,
                    packing=packed_layout,
                    same_packing=packed_layout == source.layout,
                )
            )
            result.outputs.append(packed_path)
        if anaglyph_path is not None:
            anaglyph_out = stack.enter_context(video_writer(anaglyph_path, source.info.path, n, h, encode, output))
            result.outputs.append(anaglyph_path)
        depth = np.uint16 if packed_out and packed_out.picture.deep else np.uint8
        packed_frame = np.empty((packed_size[1], packed_size[0], 3), depth) if packed_out else None
        # views are shifted straight into the frame
        halves = packed_layout.split(packed_frame) if packed_frame is not None else None

        def pictures(decoded: DecodedFrame) -> list[tuple[VideoWriter, av.VideoFrame]]:
            """The encoder's frames for one decoded frame, each with its writer (on the render thread, one frame
            at a time: ``packed_frame`` and the eye corrections' state are its alone)."""
            left, right = source.stored_views(decoded)
            settings = plan.frame_settings(decoded.index, n, h)
            if corrections is not None:
                left, right = corrections.views(decoded.index, left, right)
                settings["right_correction"] = corrections.right_correction(decoded.index)
            if burn is not None:
                left, right = burn.views(decoded.index, left, right)
            frames = []
            if packed_out is not None:
                assert packed_frame is not None  # made with packed_out
                shift_views(left, right, output_size=eye_size, out=halves, **settings)
                frames.append((packed_out, packed_out.prepare(packed_frame, decoded.frame.pts)))
            if anaglyph_out is not None:
                wide = wide_views(left, right, halves, eye_size, settings)
                if wide[0].dtype == np.uint16:  # the anaglyph is 8-bit: a viewing aid, not a master
                    wide = rgb48_to_rgb24(wide[0]), rgb48_to_rgb24(wide[1])
                frames.append((anaglyph_out, anaglyph_out.prepare(anaglyph(*wide, anaglyph_method), decoded.frame.pts)))
            return frames

        rendered = stack.enter_context(
            contextlib.closing(mapped_ahead(pictures, source.frames(log), RENDER_AHEAD, "comfortkit-render"))
        )  # closed as the block is left, also by an error here: the render thread stops then, not when collected
        for frames in rendered:
            for writer, frame in frames:
                writer.encode(frame)
            result.frames += 1
            if on_frame:
                on_frame(result.frames)
            check()
    result.decode_errors = log.errors
    result.missing_frames = log.missing_frames
    return result
