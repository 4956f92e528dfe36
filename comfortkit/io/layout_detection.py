"""Which packing a video holds, from its container's stereo metadata or its pictures: a stereo packing has two
near-identical views; a mono video has neither. Also the rotation that no packing survives."""

from __future__ import annotations

import contextlib
from collections.abc import Generator
from pathlib import Path

import av
import av.sidedata.sidedata
import cv2
import numpy as np

from comfortkit.errors import UserError
from comfortkit.io.frames import frame_to_rgb
from comfortkit.io.layout import packing_from_aspect
from comfortkit.io.video import DecodeLog, VideoInfo, decode_frames, first_frame

_STEREO3D_SIDE_BY_SIDE, _STEREO3D_TOP_BOTTOM, _STEREO3D_FLAG_INVERT = 1, 2, 1
"""AVStereo3D type and flag values (libavutil/stereo3d.h)."""

_MKV_STEREO_MODES = {
    "left_right": ("sbs", False),
    "right_left": ("sbs", True),
    "top_bottom": ("tab", False),
    "bottom_top": ("tab", True),
}

SAME_VIEW_MIN_CORRELATION = 0.7
"""Two halves whose best-aligned correlation is below this are not two views of one scene."""
KEY_FRAME_SEARCH_S = 30.0
"""How far into the film the layout detection looks for key frames (s); demuxing that far takes a few ms a second."""
MIN_KEY_FRAMES = 3
"""Key frames showing a picture that the detection needs before it trusts them alone."""


def metadata_contradiction(info: VideoInfo, side_by_side: bool, origin: str) -> str | None:
    """A sentence when the pictures contradict the metadata's packing (its halves unlike, the other's alike)."""
    scores = halves_scores(info, max_frames=3)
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


def refuse_rotation(info: VideoInfo) -> None:
    """A UserError for video meant to be shown rotated (display matrix or ``rotate`` tag)."""
    first = first_frame(info.path)
    tagged = first.metadata.get("rotate", "0")
    rotation = first.frame.rotation if first.frame is not None else 0
    degrees = int(round(float(rotation or 0) or float(tagged if tagged.lstrip("-").isdigit() else 0))) % 360
    if degrees:
        raise UserError(
            f"'{info.path}' is meant to be shown rotated by {degrees}°, which turns its stereo packing "
            f"and disparity direction; apply the rotation first (ffmpeg -i IN -c:a copy OUT does) and analyse that."
        )


def layout_from_metadata(path: Path) -> tuple[bool, bool, str] | None:
    """(side_by_side, eyes_inverted, origin) from Matroska StereoMode or a frame's AVStereo3D side data."""
    first = first_frame(path)
    mode = first.metadata.get("stereo_mode") or first.metadata.get("STEREO_MODE")
    if mode in _MKV_STEREO_MODES:
        packing, inverted = _MKV_STEREO_MODES[mode]
        return packing == "sbs", inverted, f"stereo_mode={mode}"
    if first.frame is None:
        return None
    side_data = first.frame.side_data.get(av.sidedata.sidedata.Type.STEREO3D)
    if side_data is None or side_data.buffer_size < 8:
        return None
    raw = np.frombuffer(bytes(side_data)[:8], dtype="<i4")
    kind, flags = int(raw[0]), int(raw[1])
    if kind not in (_STEREO3D_SIDE_BY_SIDE, _STEREO3D_TOP_BOTTOM):
        return None
    return kind == _STEREO3D_SIDE_BY_SIDE, bool(flags & _STEREO3D_FLAG_INVERT), "Stereo3D side data"


def halves_scores(info: VideoInfo, max_frames: int = 6, probe_width: int = 256) -> tuple[float, float] | None:
    """(side by side, top-bottom): median likeness of the halves of early frames; None if all are flat.

    The frames are key frames at least a second apart from the first KEY_FRAME_SEARCH_S, each decoded alone
    (encoders code cuts as key frames: several shots, none of the frames between them decoded); where fewer than
    MIN_KEY_FRAMES of them show a picture, one frame a second of the first seconds, every frame decoded.
    """
    scores = _halves_of(key_frames(info), info, max_frames, probe_width)
    if len(scores[0]) < min(MIN_KEY_FRAMES, max_frames):
        scores = _halves_of(frame_a_second(info), info, max_frames, probe_width)
    if not scores[0]:
        return None
    return float(np.median(scores[0])), float(np.median(scores[1]))


def key_frames(info: VideoInfo) -> Generator[av.VideoFrame, None, None]:
    """The video's key frames at least a second apart over its first KEY_FRAME_SEARCH_S: the packets between them
    are demuxed, not decoded, and each key frame is decoded on its own (the decoder drained and reset after it)."""
    with av.open(str(info.path)) as container:
        stream = container.streams.video[0]
        decoder = stream.codec_context
        assert stream.time_base is not None  # libavformat gives every demuxed stream a time base
        start, seconds = stream.start_time or 0, float(stream.time_base)
        next_s = 0.0
        try:
            for packet in container.demux(stream):
                if packet.pts is None or not packet.is_keyframe:
                    continue
                time_s = (packet.pts - start) * seconds
                if time_s > KEY_FRAME_SEARCH_S:
                    return
                if time_s >= next_s:
                    next_s = time_s + 1.0
                    frames = decoder.decode(packet) + decoder.decode(None)
                    decoder.flush_buffers()
                    yield from frames
        except av.error.FFmpegError:
            return


def frame_a_second(info: VideoInfo) -> Generator[av.VideoFrame, None, None]:
    """One frame a second of the video, every frame decoded."""
    step = max(1, int(info.fps))
    for decoded in decode_frames(info, DecodeLog()):
        if decoded.index % step == 0:
            yield decoded.frame


def _halves_of(
    frames: Generator[av.VideoFrame, None, None], info: VideoInfo, max_frames: int, probe_width: int
) -> tuple[list[float], list[float]]:
    """The side-by-side and top-bottom likenesses of up to ``max_frames`` of ``frames`` that are not flat."""
    scores_sbs: list[float] = []
    scores_tab: list[float] = []
    height = max(2, probe_width * info.frame_height // info.frame_width)
    with contextlib.closing(frames):
        for frame in frames:
            gray = cv2.cvtColor(frame_to_rgb(frame, probe_width, height), cv2.COLOR_RGB2GRAY)
            if gray.std() < 2.0:
                continue  # a black or flat frame says nothing
            h, w = gray.shape
            scores_sbs.append(halves_alike(gray[:, : w // 2], gray[:, w // 2 : 2 * (w // 2)]))
            scores_tab.append(halves_alike(gray[: h // 2], gray[h // 2 : 2 * (h // 2)]))
            if len(scores_sbs) >= max_frames:
                break
    return scores_sbs, scores_tab


def halves_alike(first: np.ndarray, second: np.ndarray, max_shift_fraction: float = 0.1) -> float:
    """Best normalised correlation of two grayscale halves over horizontal shifts up to 10 % of width."""
    a = first.astype(np.float32)
    b = second.astype(np.float32)
    max_shift = int(b.shape[1] * max_shift_fraction)
    core = b[:, max_shift : b.shape[1] - max_shift]
    return float(cv2.matchTemplate(a, core, cv2.TM_CCOEFF_NORMED).max())
