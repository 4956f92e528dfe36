"""What a re-rendered video will be, settled before a frame is decoded: the encoder's settings, the output's
container and carried streams, the picture format an input needs, and what the output cannot keep.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import av
import av.sidedata.sidedata

from comfortkit.errors import UserError

CONTAINERS = {"mp4": "mp4", "mkv": "matroska"}
"""Output containers by file extension: their FFmpeg muxer names."""

DEEP_PIX_FMT = "yuv420p10le"
"""Pixel format of the output of an input deeper than 8 bits."""


X26X_PRESETS = (
    "ultrafast",
    "superfast",
    "veryfast",
    "faster",
    "fast",
    "medium",
    "slow",
    "slower",
    "veryslow",
    "placebo",
)
"""The preset names libx264 and libx265 know (x264/x265 --help): checked here, since for any other name the library
prints its own error line to the terminal before FFmpeg reports the failure."""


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
            raise UserError(
                f"Video encoder '{self.codec}' is not available in this FFmpeg build; try libx264."
            ) from None
        if codec.type != "video":
            raise UserError(
                f"'{self.codec}' is an {codec.type} encoder; --codec needs a video encoder such as libx264."
            )
        if not 0 <= self.crf <= 63:
            raise UserError(f"CRF must be between 0 and 63, not {self.crf}.")
        if self.codec in ("libx264", "libx265") and self.preset not in X26X_PRESETS:
            raise UserError(f"{self.codec} has no preset '{self.preset}'; use one of {', '.join(X26X_PRESETS)}.")


@dataclass(frozen=True)
class OutputSettings:
    """Where the re-rendered frames go: container extension (``mp4``/``mkv``) and which input streams follow."""

    container: str = "mp4"
    subtitles: bool = True

    def __post_init__(self) -> None:
        if self.container not in CONTAINERS:
            raise UserError(f"--container must be {' or '.join(CONTAINERS)}, not '{self.container}'.")


@dataclass(frozen=True)
class PictureFormat:
    """How the output's samples are coded: its pixel format and the input's colour tags (FFmpeg enum values)."""

    pix_fmt: str = "yuv420p"
    color_primaries: int = 2  # 2 = unspecified
    color_trc: int = 2
    colorspace: int = 2
    color_range: int = 0  # 0 = unspecified

    @property
    def deep(self) -> bool:
        """Frames go in as 16-bit RGB (``rgb48le``) rather than ``rgb24``."""
        return self.pix_fmt != "yuv420p"


def picture_format(template: str | Path, settings: EncodeSettings) -> PictureFormat:
    """The input's colour tags, and yuv420p10le for an input deeper than 8 bits (else yuv420p).

    Raises a UserError when the input is deeper than 8 bits and the encoder cannot write 10 bits.
    """
    with av.open(str(template)) as source:
        context = source.streams.video[0].codec_context
        tags = PictureFormat(
            color_primaries=int(context.color_primaries),
            color_trc=int(context.color_trc),
            colorspace=int(context.colorspace),
            color_range=int(context.color_range),
        )
        bits = context.format.components[0].bits if context.format is not None else 8
    if bits <= 8:
        return tags
    formats = {f.name for f in av.codec.Codec(settings.codec, "w").video_formats or ()}
    if DEEP_PIX_FMT not in formats:
        raise UserError(
            f"The input has {bits}-bit samples, but encoder '{settings.codec}' cannot write {DEEP_PIX_FMT}; "
            "use --codec libx264 (High 10) or libx265 (Main 10) to keep them."
        )
    return replace(tags, pix_fmt=DEEP_PIX_FMT)


def output_warnings(
    template: str | Path, settings: EncodeSettings, output: OutputSettings, same_packing: bool
) -> list[str]:
    """Sentences for what the packed output cannot carry: its stereo tag (an mp4 not encoded by libx264,
    unless the input's own tags are kept) and the input's spherical metadata (another encoder or packing)."""
    warnings = []
    spherical = spherical_input(template)
    kept = spherical_setup(template, settings, output, same_packing)[0]
    if output.container == "mp4" and settings.codec != "libx264" and not kept:
        warnings.append(
            f"an mp4 file encoded with {settings.codec} carries no stereo packing tag (only libx264 writes "
            "the frame-packing SEI here); players must be told the packing, or write Matroska with --container mkv"
        )
    if spherical is not None and not kept:
        why = (
            "Matroska output"
            if output.container == "mkv"
            else "a different packing"
            if not same_packing
            else f"--codec {settings.codec}"
        )
        warnings.append(
            f"the input's spherical (VR) metadata is not kept with {why}: it is carried only into an mp4 "
            f"file encoded by {spherical} in the input's packing; players will show the output as flat video"
        )
    return warnings


def spherical_input(template: str | Path) -> str | None:
    """The encoder that can carry ``template``'s spherical side data (its codec's libx264/libx265), or None when it has
    none.
    """
    with av.open(str(template)) as source:
        stream = source.streams.video[0]
        try:
            frame = next(source.decode(stream))
        except (StopIteration, av.error.FFmpegError):
            return None
        if frame.side_data.get(av.sidedata.sidedata.Type.SPHERICAL) is None:
            return None
        return PROFILES.get(stream.codec_context.name) and av.codec.Codec(stream.codec_context.name, "w").name


PROFILES = {"h264": ("High", "High 10"), "hevc": ("Main", "Main 10")}
"""Profiles (8-bit, 10-bit) set on a video stream built from an input's stream, whose own profile it copies."""


def default_container(template: str | Path) -> str:
    """``mkv`` for a Matroska or WebM input (it may hold what mp4 cannot: SRT/ASS subtitles, PCM audio), else
    ``mp4``.
    """
    with av.open(str(template)) as source:
        return "mkv" if "matroska" in source.format.name else "mp4"


def dropped_subtitles(template: str | Path, output: OutputSettings) -> int:
    """How many subtitle streams of ``template`` ``output`` leaves out."""
    if output.subtitles:
        return 0
    with av.open(str(template)) as source:
        return len(source.streams.subtitles)


def spherical_setup(
    template: str | Path, settings: EncodeSettings, output: OutputSettings, same_packing: bool
) -> tuple[bool, dict]:
    """Whether the packed output keeps the input's spherical side data (mp4 only), and the muxer options that takes."""
    spherical = output.container == "mp4" and same_packing and spherical_input(template) == settings.codec
    return spherical, {"strict": "unofficial"} if spherical else {}  # movenc writes sv3d/st3d only then
