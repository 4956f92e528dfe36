"""Reading stereo video with PyAV: probe, layout detection, tolerant streaming decode, eye views.

Frames are streamed (bounded memory), numbered as the file holds them and timed by their
timestamps (variable frame rate stays variable); frames lost in a broken or truncated stream
are numbered and logged as missing. Frames are converted (scaled + RGB) by FFmpeg's swscale in one pass.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

import av
import cv2
import numpy as np

from comfortkit.errors import UserError
from comfortkit.geometry import ContentFieldOfView
from comfortkit.io.layout import LAYOUTS, Layout, layout_by_name, packing_from_aspect

_STEREO3D_SIDE_BY_SIDE, _STEREO3D_TOP_BOTTOM, _STEREO3D_FLAG_INVERT = 1, 2, 1
"""AVStereo3D type and flag values (libavutil/stereo3d.h)."""

_TIMECODE = re.compile(r"\d{2}:\d{2}:\d{2}[:;.]\d{2}")

_MKV_STEREO_MODES = {
    "left_right": ("sbs", False),
    "right_left": ("sbs", True),
    "top_bottom": ("tab", False),
    "bottom_top": ("tab", True),
}

SAME_VIEW_MIN_CORRELATION = 0.7
"""Two halves whose best-aligned correlation is below this are not two views of one scene."""
MIN_EYE_VIEW_PX = (128, 72)
"""Smallest stored view of one eye (width, height) analysed. Below 128 px one pixel of disparity is
more than 0.78 %W, most of Sky's 1 %W front budget (the matchers are good to about 1 px), and the
default matcher's quarter-size range search would see under 32 px: views scaled up to the
matching width would measure the scaler, not the scene."""


@dataclass(frozen=True)
class VideoInfo:
    """What the container says of its first video stream."""

    path: Path
    frame_width: int
    frame_height: int
    fps: float
    frame_count: int
    """Frames the file shows: the container's count less the samples its edit list trims, else duration x
    average rate."""
    duration_s: float
    codec: str
    audio_streams: int
    frames_from_container: bool = False
    """Whether ``frame_count`` is the container's own count (else it is duration x average rate)."""
    timecode: str | None = None
    """The start timecode the container states (QuickTime tmcd track, Matroska/MXF tag), if any."""

    @property
    def description(self) -> str:
        return (
            f"{self.frame_width}x{self.frame_height} {self.codec} at {self.fps:.3f} fps, "
            f"{self.frame_count} frames ({self.duration_s:.1f} s)"
        )


@dataclass
class DecodeLog:
    """What went wrong while decoding: kept so the report can say which frames are missing."""

    errors: list[str] = field(default_factory=list)
    missing_frames: list[tuple[int, int]] = field(default_factory=list)
    """(first, last) inclusive ranges of frame indices that never decoded."""


@dataclass(frozen=True)
class DecodedFrame:
    """One coded frame (both eyes packed, or one eye's file), its index and presentation time (s)."""

    index: int
    time_s: float
    frame: av.VideoFrame
    right_frame: av.VideoFrame | None = None


TEXT_DEMUXERS = frozenset({"tty"})
"""FFmpeg demuxers that turn any text file into 'video' (ANSI art rendered as frames): never stereo footage."""


def probe(path: str | Path) -> VideoInfo:
    """Container facts of a video file; a UserError for a missing file or one with no video."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"Input '{path}' does not exist.")
    if not path.is_file():
        raise UserError(f"Input '{path}' is not a file.")
    try:
        with av.open(str(path)) as container:
            if not container.streams.video:
                raise UserError(f"'{path}' holds no video stream.")
            if container.format.name in TEXT_DEMUXERS:
                raise UserError(f"'{path}' is a text file, not a video (FFmpeg would draw its characters as frames).")
            stream = container.streams.video[0]
            fps = float(stream.average_rate or stream.guessed_rate or 0) or 25.0
            duration_s = (
                float(stream.duration * stream.time_base)
                if stream.duration
                else (container.duration / av.time_base if container.duration else 0.0)
            )
            frames = _shown_samples(stream) or int(round(duration_s * fps))
            info = VideoInfo(
                path,
                stream.codec_context.width,
                stream.codec_context.height,
                fps,
                frames,
                duration_s,
                stream.codec_context.name,
                len(container.streams.audio),
                stream.frames > 0,
                _start_timecode(container),
            )
    except (av.error.FFmpegError, UnicodeDecodeError) as error:
        raise UserError(f"'{path}' is not a video FFmpeg can read ({error.__class__.__name__}).") from None
    if info.frame_width < 16 or info.frame_height < 16:
        raise UserError(f"'{path}' is {info.frame_width}x{info.frame_height}: too small to hold a stereo pair.")
    return info


def _shown_samples(stream) -> int:
    """The container's frame count less the samples its edit list trims (0 where it gives no count).

    A clip cut from a film without re-encoding (ffmpeg -ss 1.3 -t 2 -c copy) keeps the samples from the
    keyframe before its start, which the frames it shows are decoded from; FFmpeg's index marks the trimmed
    ones discard, and they decode to nothing.
    """
    if not stream.frames:
        return 0
    return stream.frames - sum(entry.is_discard for entry in stream.index_entries)


def _start_timecode(container) -> str | None:
    """The ``timecode`` tag (HH:MM:SS:FF, ';' or '.' before FF for drop-frame) of the first video stream, else of a
    data (tmcd) stream or the container; a tag that is not a timecode is not one."""
    tagged = [*container.streams.video[:1], *container.streams.data, container]
    for item in tagged:
        for key, value in item.metadata.items():
            if key.lower() == "timecode" and _TIMECODE.fullmatch(value.strip()):
                return value.strip()
    return None


ON_GRID_TOLERANCE = 0.1
"""A timestamp step within this fraction of a whole number of nominal frame periods keeps a stream constant-rate."""
TIMESTAMP_GAP_FACTOR = 4.0
"""In a variable-rate stream, a step of this many median steps or more is a gap of lost frames.

Variable frame rate moves the step around its median (a phone's 1/30 s dropping to 1/15 s); a
stream that lost packets jumps by many steps at once.
"""


def decode_frames(info: VideoInfo, log_: DecodeLog) -> Iterator[DecodedFrame]:
    """Every decodable frame of the first video stream, in file order, timed by its timestamp.

    Frames are numbered as the file holds them (variable frame rate stays variable: no frame
    grid is imposed). Frames known lost get numbers too, so later frames keep theirs: a packet
    that fails to decode; a timestamp step of two or more frame periods while every step is a
    whole number of periods of the average rate (constant rate), else one of
    TIMESTAMP_GAP_FACTOR median steps or more (variable rate); and, at
    the end, frames the container promised (its frame count, else its duration) that never came.
    A gap among the decoder's final frames loses nothing when the file holds all its container
    promises and the gap's frames would all have been decoded after its last packet: a stream-copy
    cut ending mid-GOP (ffmpeg -t 3 -c copy) leaves out the B-frames coded after its last packet.
    All are logged; an unreadable container tail ends the stream with what was decoded.
    """
    with av.open(str(info.path)) as container:
        stream = container.streams.video[0]
        stream.thread_type = "AUTO"
        start_pts = stream.start_time or 0
        time_base = float(stream.time_base)
        index, previous_s, lost_packets, on_grid, last_dts_s, cut_frames = 0, None, 0, True, None, 0
        period_s = 1.0 / info.fps
        steps: list[float] = []
        where = lambda: f"frame {index}"  # noqa: E731 (read when an error is logged: the frame decoding is at)
        for packet, frames in decoded_packets(container, stream, log_, where):
            if frames is None:
                lost_packets += packet.size > 0
                continue
            if packet.dts is not None:
                dts_s = (packet.dts - start_pts) * time_base
                last_dts_s = dts_s if last_dts_s is None else max(last_dts_s, dts_s)
            cut_tail = (  # the decoder's final frames, numbered on without gaps, are all the container promises
                packet.size == 0
                and last_dts_s is not None
                and bool(frames)
                and frames[-1].pts is not None
                and _holds_promised(info, index + len(frames), (frames[-1].pts - start_pts) * time_base, steps)
            )
            for frame in frames:
                step_s = float(np.median(steps)) if steps else 1.0 / info.fps
                time_s = (
                    (frame.pts - start_pts) * time_base
                    if frame.pts is not None
                    else (0.0 if previous_s is None else previous_s + step_s)
                )
                gap = 0
                if previous_s is not None and time_s > previous_s:
                    periods = (time_s - previous_s) / period_s
                    on_grid = on_grid and round(periods) >= 1 and abs(periods - round(periods)) <= ON_GRID_TOLERANCE
                    if on_grid:
                        gap = int(round(periods)) - 1
                    elif time_s - previous_s >= TIMESTAMP_GAP_FACTOR * step_s:
                        gap = int(round((time_s - previous_s) / step_s)) - 1
                    else:
                        steps.append(time_s - previous_s)
                        del steps[:-64]  # the recent steps: the rate may change along the file
                if gap and cut_tail and _coded_after(previous_s, last_dts_s, cut_frames, step_s):
                    cut_frames, gap = cut_frames + gap, 0
                lost = max(lost_packets, gap)
                if lost:
                    log_.missing_frames.append((index, index + lost - 1))
                    index += lost
                lost_packets = 0
                yield DecodedFrame(index, time_s, frame)
                index, previous_s = index + 1, time_s
        step_s = float(np.median(steps)) if steps else 1.0 / info.fps
        _log_missing_tail(info, index, None if previous_s is None else previous_s + step_s, step_s, log_)


def _holds_promised(info: VideoInfo, frames: int, last_s: float, steps: list[float]) -> bool:
    """Whether ``frames`` frames, the last shown at ``last_s`` (s), are all the container promises; ``steps``: the
    recent timestamp steps (s), whose median is a frame's duration (else the average rate's period)."""
    step_s = float(np.median(steps)) if steps else 1.0 / info.fps
    return _promised_frames(info, frames, last_s + step_s, step_s)[0] <= frames


def _coded_after(previous_s: float, last_dts_s: float, earlier: int, step_s: float) -> bool:
    """Whether the frames of a gap after the frame shown at ``previous_s`` (s) can all be coded after the file's last
    packet (decoded at ``last_dts_s``, s) and the ``earlier`` frames of such gaps before it, a decode step of
    ``step_s`` (s) each: no frame is shown before it is decoded."""
    return previous_s >= last_dts_s + (earlier - ON_GRID_TOLERANCE) * step_s


def decoded_packets(
    container, stream, log_: DecodeLog, where: Callable[[], str]
) -> Iterator[tuple[av.Packet, list[av.VideoFrame] | None]]:
    """Each packet of ``stream`` with its decoded frames, None where it failed to decode; an unreadable container
    tail ends the stream. Both are logged, placed by ``where()`` (e.g. "frame 12")."""
    packets = container.demux(stream)
    while True:
        try:
            packet = next(packets)
        except StopIteration:
            return
        except av.error.FFmpegError as error:
            log_.errors.append(f"stream unreadable from {where()} on: {error}")
            return
        try:
            frames = packet.decode()
        except av.error.FFmpegError as error:
            log_.errors.append(f"a packet near {where()} failed to decode: {error}")
            frames = None
        yield packet, frames


def _promised_frames(info: VideoInfo, decoded_frames: int, end_s: float | None, step_s: float) -> tuple[int, str]:
    """The frames the container promises and the clause saying so: its frame count, else ``decoded_frames`` and
    those its duration lasts past ``end_s`` (s, the end of the last decoded frame) at ``step_s`` (s) a frame."""
    if info.frames_from_container:
        return info.frame_count, f"its container promises {info.frame_count} frames"
    shortfall_s = info.duration_s - (end_s or 0.0)
    promised = decoded_frames + (int(round(shortfall_s / step_s)) if shortfall_s > 1.5 * step_s else 0)
    return promised, f"its container promises {info.duration_s:.2f} s"


def _log_missing_tail(
    info: VideoInfo, decoded_frames: int, end_s: float | None, step_s: float, log_: DecodeLog
) -> None:
    """Log the frames the container promised past the last decoded one (a truncated file)."""
    promised, why = _promised_frames(info, decoded_frames, end_s, step_s)
    if promised > decoded_frames:
        log_.errors.append(
            f"the video ends after {decoded_frames} frames ({end_s or 0.0:.2f} s) but {why}: "
            f"the file is probably truncated"
        )
        log_.missing_frames.append((decoded_frames, promised - 1))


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


def frame_thumbnail_bgr(frame: av.VideoFrame, max_width: int) -> np.ndarray:
    """A small BGR picture of a whole coded frame, about ``max_width`` px wide, for cut detection.

    8-bit 4:2:0 frames are subsampled plane by plane (no scaler: a fraction of a millisecond at
    1080p); other formats go through swscale.
    """
    if frame.format.name in ("yuv420p", "yuvj420p"):
        step = max(1, round(frame.width / max_width / 2))  # chroma step; luma takes twice it
        luma = _plane(frame, 0)[:: 2 * step, :: 2 * step]
        u, v = _plane(frame, 1)[::step, ::step], _plane(frame, 2)[::step, ::step]
        h, w = min(luma.shape[0], u.shape[0]), min(luma.shape[1], u.shape[1])
        return cv2.cvtColor(np.dstack([luma[:h, :w], u[:h, :w], v[:h, :w]]), cv2.COLOR_YUV2BGR)
    height = max(2, round(frame.height * max_width / frame.width))
    return cv2.cvtColor(frame_to_rgb(frame, max_width, height, interpolation="FAST_BILINEAR"), cv2.COLOR_RGB2BGR)


def _plane(frame: av.VideoFrame, index: int) -> np.ndarray:
    plane = frame.planes[index]
    return np.frombuffer(plane, np.uint8).reshape(plane.height, plane.line_size)[:, : plane.width]


@dataclass(frozen=True)
class StereoSource:
    """A stereo video ready to read: the file(s), the packing, eye order and how it was decided."""

    info: VideoInfo
    layout: Layout
    swap_eyes: bool
    layout_reason: str
    right_info: VideoInfo | None = None
    layout_warning: str | None = None
    """Set when the container's stereo metadata and the pictures disagree."""
    field_of_view: ContentFieldOfView | None = None
    """What one eye's image covers, where the file says (spatial video hfov, spherical projection)."""
    shot_starts: tuple[int, ...] | None = None
    """First frame of each new shot when the input fixes them (a folder of photos), else None: detected."""

    @property
    def warnings(self) -> tuple[str, ...]:
        """What the reader could not settle from the file (e.g. which view is which eye)."""
        return ()

    def format_details(self) -> dict:
        """Format-specific facts for summary.json's layout block (spatial metadata, ...)."""
        return {}

    @property
    def eye_width_px(self) -> int:
        """Per-eye unsqueezed width N: the width disparity is measured at."""
        return self.layout.eye_size(self.info.frame_width, self.info.frame_height)[0]

    @property
    def eye_height_px(self) -> int:
        return self.layout.eye_size(self.info.frame_width, self.info.frame_height)[1]

    def frames(self, log_: DecodeLog) -> Iterator[DecodedFrame]:
        """Decoded frames; in two-file mode each carries the right eye's frame of the same index."""
        left = decode_frames(self.info, log_)
        if self.right_info is None:
            yield from left
            return
        right = decode_frames(self.right_info, log_)
        pending: DecodedFrame | None = None
        for frame in left:
            while pending is None or pending.index < frame.index:
                pending = next(right, None)
                if pending is None:
                    log_.errors.append(f"the right-eye file ends before frame {frame.index}")
                    return
            if pending.index == frame.index:
                yield DecodedFrame(frame.index, frame.time_s, frame.frame, pending.frame)

    def views_rgb(self, decoded: DecodedFrame, width: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) RGB views, unsqueezed; scaled to ``width`` (per-eye aspect kept) if given.

        Without ``width`` the views come at the per-eye unsqueezed size N x H.
        """
        eye_w, eye_h = self.eye_width_px, self.eye_height_px
        out_w = width or eye_w
        out_h = max(2, int(round(eye_h * out_w / eye_w)))
        if decoded.right_frame is not None:
            first = frame_to_rgb(decoded.frame, out_w, out_h)
            second = frame_to_rgb(decoded.right_frame, out_w, out_h)
        else:
            packed = frame_to_rgb(decoded.frame, out_w * self.layout.columns, out_h * self.layout.rows)
            first, second = self.layout.split(packed)
        return self.eyes(first, second)

    def stored_views(self, decoded: DecodedFrame) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) RGB views as coded in the file (squeezed views stay squeezed): uint8, or uint16
        (``rgb48le``) for samples deeper than 8 bits, which the packed output keeps."""
        rgb = "rgb48le" if is_deep(decoded.frame) else "rgb24"
        if decoded.right_frame is not None:
            first, second = decoded.frame.to_ndarray(format=rgb), decoded.right_frame.to_ndarray(format=rgb)
        else:
            first, second = self.layout.split(decoded.frame.to_ndarray(format=rgb))
        return self.eyes(first, second)

    def eyes(self, first, second) -> tuple:
        """(left, right) of two views in stored order: the first view is the right eye with --swap-eyes."""
        return (second, first) if self.swap_eyes else (first, second)

    @property
    def input_paths(self) -> list[Path]:
        """The files read: the video (or the left eye's), and the right eye's when each eye is its own file."""
        return [self.info.path] + ([self.right_info.path] if self.right_info else [])


def open_stereo(
    path: str | Path, layout: str = "auto", right: str | Path | None = None, swap_eyes: bool = False
) -> StereoSource:
    """Probe the input and settle its layout: named, from container metadata, or detected.

    Photos and multiview HEVC are recognised first. Detection compares the two halves of a few
    early frames (side by side and stacked): a stereo packing has two near-identical views; a mono
    video has neither and is refused. Container metadata is checked against the same comparison,
    and a strong disagreement is a warning. Rotated video and eye views below MIN_EYE_VIEW_PX are
    refused. Spherical metadata (VR180/360) gives the views' field of view.
    """
    from comfortkit.io.photos import is_photo_input, open_photos

    if right is None and is_photo_input(path):
        return open_photos(path, layout, swap_eyes)
    source = _settle_layout(probe(path), layout, right, swap_eyes)
    _refuse_rotation(source.info)
    eye_w, eye_h = source.layout.stored_eye_size(source.info.frame_width, source.info.frame_height)
    if eye_w < MIN_EYE_VIEW_PX[0] or eye_h < MIN_EYE_VIEW_PX[1]:
        raise UserError(
            f"'{source.info.path}' holds {eye_w}x{eye_h} px per eye ({source.layout.name}), below the "
            f"{MIN_EYE_VIEW_PX[0]}x{MIN_EYE_VIEW_PX[1]} px minimum where one pixel of disparity is still "
            f"under 0.8 %W of the width."
        )
    if source.right_info is None and source.field_of_view is None:
        from comfortkit.io.spherical import spherical_field_of_view

        field_of_view = spherical_field_of_view(source.info.path)
        if field_of_view is not None:
            source = replace(source, field_of_view=field_of_view)
    return source


def _settle_layout(info: VideoInfo, layout: str, right: str | Path | None, swap_eyes: bool) -> StereoSource:
    if right is None and layout in ("auto", "mv-hevc"):
        from comfortkit.io.mvhevc import is_mvhevc, open_mvhevc

        if is_mvhevc(info.path):
            return open_mvhevc(info, swap_eyes)
        if layout == "mv-hevc":
            raise UserError(f"'{info.path}' is not multiview HEVC (no second layer); choose another --layout.")
    if right is not None:
        right_info = probe(right)
        if (right_info.frame_width, right_info.frame_height) != (info.frame_width, info.frame_height):
            raise UserError(
                f"The left ({info.frame_width}x{info.frame_height}) and right "
                f"({right_info.frame_width}x{right_info.frame_height}) files differ in size."
            )
        return StereoSource(info, LAYOUTS["two-files"], swap_eyes, "two files", right_info)
    if layout != "auto":
        chosen = layout_by_name(layout)
        if chosen.name == "two-files":
            raise UserError("Layout two-files needs the right eye's file: pass --right FILE.")
        return StereoSource(info, chosen, swap_eyes, "given")
    if info.frame_width < MIN_EYE_VIEW_PX[0] or info.frame_height < MIN_EYE_VIEW_PX[1]:
        raise UserError(
            f"'{info.path}' is {info.frame_width}x{info.frame_height} px, smaller than one eye's "
            f"{MIN_EYE_VIEW_PX[0]}x{MIN_EYE_VIEW_PX[1]} px minimum."
        )
    from_metadata = _layout_from_metadata(info.path)
    if from_metadata is not None:
        side_by_side, inverted, origin = from_metadata
        found = packing_from_aspect(side_by_side, info.frame_width, info.frame_height)
        reason, warning = f"container metadata ({origin})", _metadata_contradiction(info, side_by_side, origin)
        return StereoSource(
            info, found, swap_eyes != inverted, reason + (f"; {warning}" if warning else ""), layout_warning=warning
        )
    scores = _halves_scores(info)
    if scores is None:
        raise UserError(
            f"'{info.path}' shows no picture in its first seconds to detect the stereo layout from; pass --layout."
        )
    sbs, tab = scores
    best = max(sbs, tab)
    if best < SAME_VIEW_MIN_CORRELATION:
        raise UserError(
            f"'{info.path}' looks like mono video (its halves correlate at most {best:.2f}, "
            f"stereo views reach {SAME_VIEW_MIN_CORRELATION}); pass --layout if it is stereo."
        )
    found = packing_from_aspect(sbs >= tab, info.frame_width, info.frame_height)
    return StereoSource(info, found, swap_eyes, f"detected (halves correlate {best:.2f})")


def _metadata_contradiction(info: VideoInfo, side_by_side: bool, origin: str) -> str | None:
    """A sentence when the pictures contradict the metadata's packing (its halves unlike, the other's alike)."""
    scores = _halves_scores(info, max_frames=3)
    if scores is None:
        return None
    claimed, other = scores if side_by_side else scores[::-1]
    if claimed >= SAME_VIEW_MIN_CORRELATION or other < SAME_VIEW_MIN_CORRELATION:
        return None
    names = ("side by side", "top-bottom") if side_by_side else ("top-bottom", "side by side")
    suggestion = packing_from_aspect(not side_by_side, info.frame_width, info.frame_height).name
    return (
        f"the container's {origin} says {names[0]}, but the pictures disagree: halves {names[0]} correlate "
        f"{claimed:.2f}, {names[1]} {other:.2f}; pass --layout {suggestion} if the metadata is wrong"
    )


def _refuse_rotation(info: VideoInfo) -> None:
    """A UserError for video meant to be shown rotated (display matrix or ``rotate`` tag)."""
    with av.open(str(info.path)) as container:
        stream = container.streams.video[0]
        tagged = stream.metadata.get("rotate", "0")
        try:
            rotation = next(container.decode(stream)).rotation
        except (StopIteration, av.error.FFmpegError):
            rotation = 0
    degrees = int(round(float(rotation or 0) or float(tagged if tagged.lstrip("-").isdigit() else 0))) % 360
    if degrees:
        raise UserError(
            f"'{info.path}' is meant to be shown rotated by {degrees}°, which turns its stereo packing "
            f"and disparity direction; apply the rotation first (ffmpeg -i IN -c:a copy OUT does) and analyse that."
        )


def _layout_from_metadata(path: Path) -> tuple[bool, bool, str] | None:
    """(side_by_side, eyes_inverted, origin) from Matroska StereoMode or a frame's AVStereo3D side data."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        mode = stream.metadata.get("stereo_mode") or stream.metadata.get("STEREO_MODE")
        if mode in _MKV_STEREO_MODES:
            packing, inverted = _MKV_STEREO_MODES[mode]
            return packing == "sbs", inverted, f"stereo_mode={mode}"
        try:
            frame = next(container.decode(stream))
        except (StopIteration, av.error.FFmpegError):
            return None
        side_data = frame.side_data.get(av.sidedata.sidedata.Type.STEREO3D)
        if side_data is None or side_data.buffer_size < 8:
            return None
        raw = np.frombuffer(bytes(side_data)[:8], dtype="<i4")
        kind, flags = int(raw[0]), int(raw[1])
        if kind not in (_STEREO3D_SIDE_BY_SIDE, _STEREO3D_TOP_BOTTOM):
            return None
        return kind == _STEREO3D_SIDE_BY_SIDE, bool(flags & _STEREO3D_FLAG_INVERT), "Stereo3D side data"


def _halves_scores(info: VideoInfo, max_frames: int = 6, probe_width: int = 256) -> tuple[float, float] | None:
    """(side by side, top-bottom): median likeness of the halves of early frames; None if all are flat."""
    step = max(1, int(info.fps))  # one frame a second over the first few seconds
    scores_sbs, scores_tab = [], []
    log_ = DecodeLog()
    for decoded in decode_frames(info, log_):
        if decoded.index % step:
            continue
        gray = cv2.cvtColor(
            frame_to_rgb(decoded.frame, probe_width, max(2, probe_width * info.frame_height // info.frame_width)),
            cv2.COLOR_RGB2GRAY,
        )
        if gray.std() < 2.0:
            continue  # a black or flat frame says nothing
        h, w = gray.shape
        scores_sbs.append(_halves_alike(gray[:, : w // 2], gray[:, w // 2 : 2 * (w // 2)]))
        scores_tab.append(_halves_alike(gray[: h // 2], gray[h // 2 : 2 * (h // 2)]))
        if len(scores_sbs) >= max_frames:
            break
    if not scores_sbs:
        return None
    return float(np.median(scores_sbs)), float(np.median(scores_tab))


def _halves_alike(first: np.ndarray, second: np.ndarray, max_shift_fraction: float = 0.1) -> float:
    """Best normalised correlation of two grayscale halves over horizontal shifts up to 10 % of width."""
    a = first.astype(np.float32)
    b = second.astype(np.float32)
    max_shift = int(b.shape[1] * max_shift_fraction)
    core = b[:, max_shift : b.shape[1] - max_shift]
    return float(cv2.matchTemplate(a, core, cv2.TM_CCOEFF_NORMED).max())
