"""Reading video with PyAV: probe a file, stream-decode its frames tolerantly, account for the frames it lost.

Frames are streamed (bounded memory), numbered as the file holds them and timed by their timestamps (variable frame
rate stays variable); frames lost in a broken or truncated stream are numbered and logged as missing.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import av
import numpy as np
from av.container import InputContainer
from av.stream import Stream

from comfortkit.errors import UserError

_TIMECODE = re.compile(r"\d{2}:\d{2}:\d{2}[:;.]\d{2}")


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
            assert stream.time_base is not None  # libavformat gives every demuxed stream a time base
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


@dataclass(frozen=True)
class FirstFrame:
    """The first video stream's metadata tags and its first decoded frame (None where none decodes): what the
    rotation, layout-metadata and spherical checks of opening an input read."""

    metadata: dict[str, str]
    frame: av.VideoFrame | None


def first_frame(path: str | Path) -> FirstFrame:
    """The input's FirstFrame, decoded once per version of the file (its path, size and modification time): opening
    an input asks for it three times, and each decode of a first 1080p frame costs about 0.1 s."""
    status = Path(path).stat()
    return _first_frame(str(path), status.st_size, status.st_mtime_ns)


@functools.lru_cache(maxsize=2)
def _first_frame(path: str, size: int, modified_ns: int) -> FirstFrame:
    with av.open(path) as container:
        stream = container.streams.video[0]
        try:
            frame = next(container.decode(stream))
        except (StopIteration, av.error.FFmpegError):
            frame = None
        return FirstFrame(dict(stream.metadata), frame)


def _shown_samples(stream: av.VideoStream) -> int:
    """The container's frame count less the samples its edit list trims (0 where it gives no count).

    A clip cut from a film without re-encoding (ffmpeg -ss 1.3 -t 2 -c copy) keeps the samples from the
    keyframe before its start, which the frames it shows are decoded from; FFmpeg's index marks the trimmed
    ones discard, and they decode to nothing.
    """
    if not stream.frames:
        return 0
    return stream.frames - sum(entry.is_discard for entry in stream.index_entries)


def _start_timecode(container: InputContainer) -> str | None:
    """The ``timecode`` tag (HH:MM:SS:FF, ';' or '.' before FF for drop-frame) of the first video stream, else of a
    data (tmcd) stream or the container; a tag that is not a timecode is not one."""
    tagged: list[Stream | InputContainer] = [*container.streams.video[:1], *container.streams.data, container]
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
        assert stream.time_base is not None  # libavformat gives every demuxed stream a time base
        time_base = float(stream.time_base)
        previous_s: float | None
        last_dts_s: float | None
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
                and holds_promised(info, index + len(frames), (frames[-1].pts - start_pts) * time_base, steps)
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
                if (
                    gap  # set only after a previous frame
                    and cut_tail  # only once a packet had a dts
                    and previous_s is not None
                    and last_dts_s is not None
                    and coded_after(previous_s, last_dts_s, cut_frames, step_s)
                ):
                    cut_frames, gap = cut_frames + gap, 0
                lost = max(lost_packets, gap)
                if lost:
                    log_.missing_frames.append((index, index + lost - 1))
                    index += lost
                lost_packets = 0
                yield DecodedFrame(index, time_s, frame)
                index, previous_s = index + 1, time_s
        step_s = float(np.median(steps)) if steps else 1.0 / info.fps
        log_missing_tail(info, index, None if previous_s is None else previous_s + step_s, step_s, log_)


def holds_promised(info: VideoInfo, frames: int, last_s: float, steps: list[float]) -> bool:
    """Whether ``frames`` frames, the last shown at ``last_s`` (s), are all the container promises; ``steps``: the
    recent timestamp steps (s), whose median is a frame's duration (else the average rate's period)."""
    step_s = float(np.median(steps)) if steps else 1.0 / info.fps
    return promised_frames(info, frames, last_s + step_s, step_s)[0] <= frames


def coded_after(previous_s: float, last_dts_s: float, earlier: int, step_s: float) -> bool:
    """Whether the frames of a gap after the frame shown at ``previous_s`` (s) can all be coded after the file's last
    packet (decoded at ``last_dts_s``, s) and the ``earlier`` frames of such gaps before it, a decode step of
    ``step_s`` (s) each: no frame is shown before it is decoded."""
    return previous_s >= last_dts_s + (earlier - ON_GRID_TOLERANCE) * step_s


def decoded_packets(
    container: InputContainer, stream: av.VideoStream, log_: DecodeLog, where: Callable[[], str]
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


def promised_frames(info: VideoInfo, decoded_frames: int, end_s: float | None, step_s: float) -> tuple[int, str]:
    """The frames the container promises and the clause saying so: its frame count, else ``decoded_frames`` and
    those its duration lasts past ``end_s`` (s, the end of the last decoded frame) at ``step_s`` (s) a frame."""
    if info.frames_from_container:
        return info.frame_count, f"its container promises {info.frame_count} frames"
    shortfall_s = info.duration_s - (end_s or 0.0)
    promised = decoded_frames + (int(round(shortfall_s / step_s)) if shortfall_s > 1.5 * step_s else 0)
    return promised, f"its container promises {info.duration_s:.2f} s"


def log_missing_tail(info: VideoInfo, decoded_frames: int, end_s: float | None, step_s: float, log_: DecodeLog) -> None:
    """Log the frames the container promised past the last decoded one (a truncated file)."""
    promised, why = promised_frames(info, decoded_frames, end_s, step_s)
    if promised > decoded_frames:
        log_.errors.append(
            f"the video ends after {decoded_frames} frames ({end_s or 0.0:.2f} s) but {why}: "
            f"the file is probably truncated"
        )
        log_.missing_frames.append((decoded_frames, promised - 1))
