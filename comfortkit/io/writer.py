"""Writing re-rendered video with PyAV: one encoded video stream plus the input's audio and subtitles, remuxed.

Every setting (encoder, options, sizes, container, carried streams) can be checked up front
(``check_output``), before a frame is decoded.

The output keeps the input's video time base and every frame's timestamp, and copies the packets
of the input's audio and subtitle streams unchanged (no re-encode), interleaved by time. The file
appears only when complete (comfortkit.writing.atomic_path).
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Iterator

import av
import numpy as np

from comfortkit.errors import UserError
from comfortkit.writing import atomic_path, refuse_input_as_output

INTERLEAVE_AHEAD_S = 0.5
"""Audio/subtitle packets are muxed up to this far ahead of the last video frame written."""


CONTAINERS = {"mp4": "mp4", "mkv": "matroska"}
"""Output containers by file extension: their FFmpeg muxer names."""


@dataclass(frozen=True)
class EncodeSettings:
    """Encoder, quality and speed: CRF (lower = better, x264 default 23) and x264/x265 preset names."""

    codec: str = "libx264"
    crf: int = 18
    preset: str = "medium"

    def __post_init__(self) -> None:
        try:
            codec = av.codec.Codec(self.codec, "w")
        except Exception:
            raise UserError(f"Video encoder '{self.codec}' is not available in this FFmpeg build; try libx264.") from None
        if codec.type != "video":
            raise UserError(f"'{self.codec}' is an {codec.type} encoder; --codec needs a video encoder such as libx264.")
        if not 0 <= self.crf <= 63:
            raise UserError(f"CRF must be between 0 and 63, not {self.crf}.")


@dataclass(frozen=True)
class OutputSettings:
    """Where the re-rendered frames go: container extension (``mp4``/``mkv``) and which input streams follow."""

    container: str = "mp4"
    subtitles: bool = True

    def __post_init__(self) -> None:
        if self.container not in CONTAINERS:
            raise UserError(f"--container must be {' or '.join(CONTAINERS)}, not '{self.container}'.")


def default_container(template: str | Path) -> str:
    """``mkv`` for a Matroska or WebM input (it may hold what mp4 cannot: SRT/ASS subtitles, PCM audio), else ``mp4``."""
    with av.open(str(template)) as source:
        return "mkv" if "matroska" in source.format.name else "mp4"


def dropped_subtitles(template: str | Path, output: OutputSettings) -> int:
    """How many subtitle streams of ``template`` ``output`` leaves out."""
    if output.subtitles:
        return 0
    with av.open(str(template)) as source:
        return len(source.streams.subtitles)


def check_output(template: str | Path, sizes: list[tuple[int, int]], settings: EncodeSettings, output: OutputSettings) -> None:
    """Open the encoder and the muxer with every setting, for each frame size, before any frame is decoded.

    Raises a one-sentence UserError for an odd size, an encoder that refuses its options or the
    pixel format, or an input stream the container cannot hold.
    """
    with av.open(str(template)) as source:
        for width, height in sizes:
            for carry in (False, True):  # the encoder alone first, so a failure is blamed on the right part
                with av.open(io.BytesIO(), "w", format=CONTAINERS[output.container]) as container:
                    _add_streams(container, source, width, height, settings, output, carry)
                    try:
                        container.start_encoding()
                    except (ValueError, av.error.FFmpegError) as error:
                        if carry:
                            raise UserError(f"The input's audio or subtitle streams cannot go into an {output.container} "
                                            f"file ({_reason(error)}); write Matroska with --container mkv.") from None
                        raise UserError(f"Encoder '{settings.codec}' cannot write {width}x{height} yuv420p video into "
                                        f"{output.container} with preset '{settings.preset}' and CRF {settings.crf} "
                                        f"({_reason(error)}); try --codec libx264 --preset medium.") from None


def _reason(error: Exception) -> str:
    return getattr(error, "strerror", None) or str(error).split(";")[0]


def _add_streams(container, source, width: int, height: int, settings: EncodeSettings, output: OutputSettings,
                 carry: bool = True):
    """The encoded video stream (``source``'s rate and time base) and, if ``carry``, the carried audio/subtitle streams."""
    if width % 2 or height % 2:
        raise UserError(f"Frames of {width}x{height} px cannot be encoded as yuv420p; the width and height must be even.")
    source_video = source.streams.video[0]
    rate = source_video.average_rate or source_video.guessed_rate or Fraction(25)
    video = container.add_stream(settings.codec, rate=rate)
    video.width, video.height, video.pix_fmt = width, height, "yuv420p"
    video.time_base = source_video.time_base
    video.codec_context.time_base = source_video.time_base
    video.options = {"crf": str(settings.crf), "preset": settings.preset}
    if settings.codec == "libx265":
        video.options["x265-params"] = "log-level=error"  # x265 prints its banner and settings to stderr
    kinds = () if not carry else ("audio", "subtitle") if output.subtitles else ("audio",)
    carried = {}
    for stream in (s for s in source.streams if s.type in kinds):
        try:
            carried[stream.index] = container.add_stream_from_template(stream)
        except (ValueError, av.error.FFmpegError):
            drop = ", or leave subtitles out with --no-subtitles" if stream.type == "subtitle" else ""
            raise UserError(f"The {stream.type} stream {stream.index} ({stream.codec_context.name}) cannot go into "
                            f"an {output.container} file; write Matroska with --container mkv{drop}.") from None
    return video, carried


class VideoWriter:
    """Frames go in as RGB arrays with their input timestamps; other streams follow along."""

    def __init__(self, container, video, carried: list, packets: Iterator, input_time_base: Fraction) -> None:
        self._container, self._video, self._carried, self._packets = container, video, carried, packets
        self._time_base = input_time_base
        self._pending = None

    def write(self, rgb: np.ndarray, pts: int | None) -> None:
        """Encode one HxWx3 uint8 frame shown at ``pts`` (in the input video stream's time base)."""
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format="rgb24")
        frame.pts, frame.time_base = pts, self._time_base
        for packet in self._video.encode(frame):
            self._container.mux(packet)
        if pts is not None:
            self._mux_carried_until(float(pts * self._time_base) + INTERLEAVE_AHEAD_S)

    def _mux_carried_until(self, time_s: float) -> None:
        while True:
            if self._pending is None:
                self._pending = next(self._packets, None)
                if self._pending is None:
                    return
            packet = self._pending
            if packet.dts is not None and packet.time_base is not None and float(packet.dts * packet.time_base) > time_s:
                return
            self._pending = None
            if packet.dts is None and packet.pts is None:
                continue  # the demuxer's flush packet
            packet.stream = self._carried[packet.stream.index]
            self._container.mux(packet)

    def _finish(self) -> None:
        for packet in self._video.encode():
            self._container.mux(packet)
        self._mux_carried_until(float("inf"))


@contextlib.contextmanager
def video_writer(target: str | Path, template: str | Path, width: int, height: int, settings: EncodeSettings,
                 output: OutputSettings = OutputSettings()) -> Iterator[VideoWriter]:
    """A writer for ``target`` (in ``output.container``) with the frame rate and time base of
    ``template``'s first video stream, carrying ``template``'s audio (and subtitle, unless
    ``output.subtitles`` is off) streams.

    ``target`` must differ from ``template``: inputs are never overwritten.
    """
    target, template = Path(target), Path(template)
    refuse_input_as_output(target, [template], "--out")
    with av.open(str(template)) as source, atomic_path(target) as temporary:
        with av.open(str(temporary), "w", format=CONTAINERS[output.container]) as container:
            video, carried = _add_streams(container, source, width, height, settings, output)
            others = [source.streams[i] for i in carried]
            packets = iter(source.demux(others)) if others else iter(())
            writer = VideoWriter(container, video, carried, packets, source.streams.video[0].time_base)
            yield writer
            writer._finish()
