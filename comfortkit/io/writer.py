"""Writing re-rendered video with PyAV: one encoded video stream plus the input's audio and subtitles, remuxed.

Every setting (encoder, options, sizes, container, carried streams) can be checked up front
(``check_output``), before a frame is decoded.

The output keeps the input's video time base and every frame's timestamp, and copies the packets
of the input's audio and subtitle streams unchanged (no re-encode), interleaved by time. The file
appears only when complete (comfortkit.runtime.writing.atomic_path).

What players need to show it right:

- **depth and colour**: input deeper than 8 bits (HEVC Main10, PQ/HLG) is written as yuv420p10le
  (libx264: High 10; libx265: Main 10) from 16-bit RGB frames, and the input's colour tags
  (primaries, transfer, matrix, range) go on the encoder, which writes them into the bitstream's
  VUI and the muxer into Matroska ``Colour`` / mp4 ``colr``;
- **packing**: a packed stereo output carries Matroska ``StereoMode`` (.mkv, from the stream's
  ``stereo_mode`` tag: libavformat/matroskaenc.c) and, with libx264, a frame-packing arrangement
  SEI (x264's ``frame-packing``: 3 side by side, 4 top-bottom; left view first) that decoders
  export as AVStereo3D side data, in either container. PyAV 18 cannot attach stream side data
  other than a display matrix, so an mp4 ``st3d`` box cannot be made from nothing, and libx265
  writes no frame-packing SEI: an mp4 encoded with libx265 carries no stereo tag;
- **spherical metadata** (VR180/360 input): the input stream's own side data (AV_PKT_DATA_SPHERICAL
  and STEREO3D, which movenc.c writes as ``sv3d``/``st3d``) is carried by building the video stream
  from the input's stream (``add_stream_from_template``, which copies its codec parameters and
  their side data). That ties the encoder to the input's codec (libx264 for H.264, libx265 for
  HEVC), holds only when the output keeps the input's packing, and only in mp4: a stream built so
  loses the global-header flag, and the Matroska muxer then finds no parameter sets when its
  header is written. ``output_warnings`` says when the metadata cannot be kept.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path
from typing import cast

import av
import av.sidedata.sidedata
import numpy as np
from av.container import InputContainer, OutputContainer
from av.stream import Stream

from comfortkit.errors import UserError
from comfortkit.io.layout import Layout
from comfortkit.io.output_settings import (
    CONTAINERS,
    PROFILES,
    EncodeSettings,
    OutputSettings,
    PictureFormat,
    picture_format,
    spherical_setup,
)
from comfortkit.runtime.writing import atomic_path, refuse_input_as_output

INTERLEAVE_AHEAD_S = 0.5
"""Audio/subtitle packets are muxed up to this far ahead of the last video frame written."""


_MKV_STEREO_MODE = {"sbs": "left_right", "tab": "top_bottom"}
"""Matroska StereoMode tag values (left view first) by packing."""
_X264_FRAME_PACKING = {"sbs": 3, "tab": 4}
"""x264 ``frame-packing`` values (H.264 frame_packing_arrangement_type) by packing."""


def check_output(
    template: str | Path,
    sizes: list[tuple[int, int]],
    settings: EncodeSettings,
    output: OutputSettings,
    packing: Layout | None = None,
    same_packing: bool = False,
) -> None:
    """Open the encoder and the muxer with every setting, for each frame size, before any frame is decoded;
    the first size is the packed output's, opened with ``video_writer``'s ``packing`` and ``same_packing``.

    Raises a one-sentence UserError for an odd size, an encoder that refuses its options or the
    pixel format (10 bits for a deeper input), or an input stream the container cannot hold.
    """
    picture = picture_format(template, settings)
    spherical, options = spherical_setup(template, settings, output, same_packing)
    with av.open(str(template)) as source:
        for index, (width, height) in enumerate(sizes):
            tags = (packing, spherical) if index == 0 else (None, False)
            for carry in (False, True):  # the encoder alone first, so a failure is blamed on the right part
                with av.open(
                    io.BytesIO(), "w", format=CONTAINERS[output.container], options=options if index == 0 else {}
                ) as container:
                    _add_streams(container, source, width, height, settings, output, picture, *tags, carry=carry)
                    try:
                        container.start_encoding()
                    except (ValueError, av.error.FFmpegError) as error:
                        if carry:
                            raise UserError(
                                f"The input's audio or subtitle streams cannot go into an {output.container} "
                                f"file ({_reason(error)}); write Matroska with --container mkv."
                            ) from None
                        raise UserError(
                            f"Encoder '{settings.codec}' cannot write {width}x{height} {picture.pix_fmt} video into "
                            f"{output.container} with preset '{settings.preset}' and CRF {settings.crf} "
                            f"({_reason(error)}); try --codec libx264 --preset medium."
                        ) from None


def _reason(error: Exception) -> str:
    return getattr(error, "strerror", None) or str(error).split(";")[0]


def _add_streams(
    container: OutputContainer,
    source: InputContainer,
    width: int,
    height: int,
    settings: EncodeSettings,
    output: OutputSettings,
    picture: PictureFormat,
    packing: Layout | None = None,
    spherical: bool = False,
    carry: bool = True,
) -> tuple[av.VideoStream, dict[int, Stream]]:
    """The encoded video stream (``source``'s rate and time base, ``picture``'s format and colour tags,
    ``packing``'s stereo tags; with ``spherical``, built from ``source``'s stream to keep its side
    data) and, if ``carry``, the carried audio/subtitle streams."""
    if width % 2 or height % 2:
        raise UserError(
            f"Frames of {width}x{height} px cannot be encoded as yuv420p; the width and height must be even."
        )
    source_video = source.streams.video[0]
    assert source_video.time_base is not None  # libavformat gives every demuxed stream a time base
    rate = source_video.average_rate or source_video.guessed_rate or Fraction(25)
    if spherical:
        video = container.add_stream_from_template(source_video)
        context = video.codec_context
        context.extradata, context.bit_rate, context.framerate = None, 0, rate  # the encoder's own, CRF rate control
        context.profile = PROFILES[source_video.codec_context.name][picture.deep]
    else:
        # a video encoder's name (check_output): add_stream's stubs type the stream by the codec's literal name
        video = cast(av.VideoStream, container.add_stream(settings.codec, rate=rate))
    video.width, video.height, video.pix_fmt = width, height, picture.pix_fmt
    video.time_base = source_video.time_base
    context = video.codec_context
    context.time_base = source_video.time_base
    context.color_primaries, context.color_trc = picture.color_primaries, picture.color_trc
    context.colorspace, context.color_range = picture.colorspace, picture.color_range
    video.options = {"crf": str(settings.crf), "preset": settings.preset}
    if settings.codec == "libx265":
        video.options["x265-params"] = "log-level=error"  # x265 prints its banner and settings to stderr
    if packing is not None:
        kind = "sbs" if packing.columns == 2 else "tab"
        if output.container == "mkv":
            video.metadata["stereo_mode"] = _MKV_STEREO_MODE[kind]
        if settings.codec == "libx264":
            video.options["x264-params"] = f"frame-packing={_X264_FRAME_PACKING[kind]}"
    kinds = () if not carry else ("audio", "subtitle") if output.subtitles else ("audio",)
    carried = {}
    for stream in (s for s in source.streams if s.type in kinds):
        try:
            carried[stream.index] = container.add_stream_from_template(stream)
        except (ValueError, av.error.FFmpegError):
            drop = ", or leave subtitles out with --no-subtitles" if stream.type == "subtitle" else ""
            raise UserError(
                f"The {stream.type} stream {stream.index} ({stream.codec_context.name}) cannot go into "
                f"an {output.container} file; write Matroska with --container mkv{drop}."
            ) from None
    return video, carried


class VideoWriter:
    """Frames go in as RGB arrays with their input timestamps; other streams follow along."""

    def __init__(
        self,
        container: OutputContainer,
        video: av.VideoStream,
        carried: dict[int, Stream],
        packets: Iterator[av.Packet],
        input_time_base: Fraction,
        picture: PictureFormat,
    ) -> None:
        self._container, self._video, self._carried, self._packets = container, video, carried, packets
        self._time_base = input_time_base
        self._pending: av.Packet | None = None
        self.picture = picture

    def write(self, rgb: np.ndarray, pts: int | None) -> None:
        """Encode one HxWx3 frame (uint8, or uint16 for a deep ``picture``) shown at ``pts`` (input video time base)."""
        self.encode(self.prepare(rgb, pts))

    def prepare(self, rgb: np.ndarray, pts: int | None) -> av.VideoFrame:
        """``rgb`` (as for ``write``) as the encoder's frame: copied, converted, tagged. Touches neither the file
        nor the encoder, so it may run on another thread than ``encode``."""
        picture = self.picture
        rgb_frame = av.VideoFrame.from_ndarray(
            np.ascontiguousarray(rgb), format="rgb48le" if rgb.dtype == np.uint16 else "rgb24"
        )
        # converted here, with the matrix and range the tags state (the encoder's own conversion assumes limited range)
        frame = rgb_frame.reformat(
            format=picture.pix_fmt,
            dst_colorspace=picture.colorspace or None,
            dst_color_range=picture.color_range or None,
        )
        frame.pts, frame.time_base = pts, self._time_base
        frame.color_primaries, frame.color_trc = picture.color_primaries, picture.color_trc
        frame.colorspace, frame.color_range = picture.colorspace, picture.color_range
        return frame

    def encode(self, frame: av.VideoFrame) -> None:
        """Encode a frame from ``prepare`` and mux it, with the other streams' packets up to its time."""
        pts = frame.pts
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
            if (
                packet.dts is not None
                and packet.time_base is not None
                and float(packet.dts * packet.time_base) > time_s
            ):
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
def video_writer(
    target: str | Path,
    template: str | Path,
    width: int,
    height: int,
    settings: EncodeSettings,
    output: OutputSettings = OutputSettings(),
    packing: Layout | None = None,
    same_packing: bool = False,
) -> Iterator[VideoWriter]:
    """A writer for ``target`` (in ``output.container``) with the frame rate, time base, bit depth and
    colour tags of ``template``'s first video stream, carrying ``template``'s audio (and subtitle,
    unless ``output.subtitles`` is off) streams; ``packing`` (a two-view layout) tags it as stereo,
    and ``same_packing`` (it is the input's) lets it keep the input's spherical metadata.

    ``target`` must differ from ``template``: inputs are never overwritten.
    """
    target, template = Path(target), Path(template)
    refuse_input_as_output(target, [template], "--out")
    picture = picture_format(template, settings)
    spherical, options = spherical_setup(template, settings, output, same_packing)
    with av.open(str(template)) as source, atomic_path(target) as temporary:
        with av.open(str(temporary), "w", format=CONTAINERS[output.container], options=options) as container:
            video, carried = _add_streams(
                container, source, width, height, settings, output, picture, packing, spherical
            )
            others = [source.streams[i] for i in carried]
            packets = iter(source.demux(others)) if others else iter(())
            input_time_base = source.streams.video[0].time_base
            assert input_time_base is not None  # libavformat gives every demuxed stream a time base
            writer = VideoWriter(container, video, carried, packets, input_time_base, picture)
            yield writer
            writer._finish()
