"""Apple spatial video (MV-HEVC): detect it, read its spatial metadata, decode both views, each eye from side data.

FFmpeg >= 7.1 decodes the second layer when the decoder option ``view_ids=-1`` is set; the two
views then come out one after the other at the same pts, each with a view-id entry and an
AVStereo3D side data entry saying which eye it is (libavutil/stereo3d.h). The eye is never
assumed from the order: it comes from that side data, else from the file's ``vexu``/``eyes/stri``
box (ISOBMFF spatial extensions, Apple 2024), and when neither says, a warning is kept and
``--swap-eyes`` is the override.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

import av
import av.sidedata.sidedata
import numpy as np
import numpy.typing as npt

from comfortkit.display import ContentFieldOfView
from comfortkit.io.source import StereoSource
from comfortkit.io.video import DecodedFrame, DecodeLog, VideoInfo, decoded_packets

MULTILAYER_DISPOSITION = 1 << 21
"""AV_DISPOSITION_MULTILAYER (libavformat/avformat.h): set by the mov demuxer for an lhvC sample entry."""
STEREO3D_VIEW_EYES = {1: "left", 2: "right"}
"""AVStereo3DView values (AV_STEREO3D_VIEW_LEFT, _RIGHT); 0 = packed, 3 = unspecified."""
PRIMARY_EYES = {1: "left", 2: "right"}
"""AVStereo3DPrimaryEye values."""
_STEREO3D_LAYOUT = struct.Struct("<iiiiIiiii")
"""type, flags, view, primary_eye, baseline (µm), disparity adjustment num/den, hfov num/den (deg)."""
_PROJECTIONS = {b"rect": "rectilinear", b"equi": "equirectangular", b"hequ": "half-equirectangular", b"fish": "fisheye"}
"""prji projection kinds (ISOBMFF spatial extensions)."""


@dataclass(frozen=True)
class SpatialMetadata:
    """Spatial-video facts from the file (None where it does not say)."""

    baseline_mm: float | None = None
    hfov_deg: float | None = None
    horizontal_disparity_adjustment_pct: float | None = None
    """Apple's horizontal disparity adjustment in %W (stored as 1/10000 of the eye width)."""
    hero_eye: str | None = None
    projection: str | None = None
    eye_views_reversed: bool | None = None
    """From ``stri``: the first layer is the right eye."""

    def shown_disparity_pct(self, disparity_pct: npt.ArrayLike) -> np.ndarray:
        """Disparity (%W) as a player shows it after the horizontal disparity adjustment ``a``: ``d - a``.

        Apple documents the value as a relative shift of the left and right images that changes the
        zero-parallax plane, in 1/10000 of the eye-view width (CoreMedia,
        kCMFormatDescriptionExtension_HorizontalDisparityAdjustment; CoreVideo,
        kCVImageBufferHorizontalDisparityAdjustmentKey), but not its direction. The sign taken here is
        inferred: iPhone and Vision Pro cameras are parallel, so every recorded point has ``d > 0`` and
        the positive values they write (about +2 %) can only move the scene back onto the zero plane.
        """
        return np.asarray(disparity_pct, dtype=np.float64) - (self.horizontal_disparity_adjustment_pct or 0.0)


def is_mvhevc(path: Path) -> bool:
    """Whether the first video stream is multi-layer HEVC (FFmpeg's multilayer disposition, from ``lhvC``)."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        return stream.codec_context.name == "hevc" and bool(int(stream.disposition) & MULTILAYER_DISPOSITION)


def stereo3d_fields(frame: av.VideoFrame) -> dict | None:
    """A frame's AVStereo3D side data as a dict (view, primary_eye, baseline_um, ...), or None."""
    side_data = frame.side_data.get(av.sidedata.sidedata.Type.STEREO3D)
    if side_data is None or side_data.buffer_size < _STEREO3D_LAYOUT.size:
        return None
    kind, flags, view, primary, baseline_um, adj_num, adj_den, fov_num, fov_den = _STEREO3D_LAYOUT.unpack_from(
        bytes(side_data)
    )
    return {
        "type": kind,
        "flags": flags,
        "view": view,
        "primary_eye": primary,
        "baseline_um": baseline_um,
        "disparity_adjustment": adj_num / adj_den if adj_den else None,
        "hfov_deg": fov_num / fov_den if fov_den else None,
    }


def eye_of_frame(frame: av.VideoFrame) -> str | None:
    """'left' or 'right' from the frame's Stereo3D view, None when it does not say."""
    fields = stereo3d_fields(frame)
    return None if fields is None else STEREO3D_VIEW_EYES.get(fields["view"])


def assign_eyes(
    views: list[av.VideoFrame], eye_views_reversed: bool | None
) -> tuple[av.VideoFrame, av.VideoFrame, str]:
    """(left, right, how) for the two views of one instant, in any order.

    The frames' Stereo3D side data decides; else the ``stri`` box (first layer is the left eye
    unless it says the views are reversed); else the stream order, and ``how`` says it is a guess.
    """
    first, second = views
    eyes = (eye_of_frame(first), eye_of_frame(second))
    if set(eyes) == {"left", "right"}:
        return (first, second, "Stereo3D side data") if eyes[0] == "left" else (second, first, "Stereo3D side data")
    if eye_views_reversed is not None:
        return (second, first, "vexu stri box") if eye_views_reversed else (first, second, "vexu stri box")
    return first, second, "unknown"


def read_spatial_boxes(path: Path) -> SpatialMetadata:
    """The ``vexu`` and ``hfov`` boxes of the first HEVC sample entry (moov/trak/.../stsd/hvc1), if any."""
    boxes = _sample_entry_children(path)
    if boxes is None:
        return SpatialMetadata()
    found: dict[str, bytes] = {}
    _collect_leaves(boxes, found)
    stri = found.get("stri")
    hero = found.get("hero")
    return SpatialMetadata(
        baseline_mm=struct.unpack(">I", found["blin"][4:8])[0] / 1000.0 if "blin" in found else None,
        hfov_deg=struct.unpack(">I", found["hfov"][:4])[0] / 1000.0 if "hfov" in found else None,
        horizontal_disparity_adjustment_pct=struct.unpack(">i", found["dadj"][4:8])[0] / 100.0
        if "dadj" in found
        else None,
        hero_eye={1: "left", 2: "right"}.get(hero[4]) if hero else None,
        projection=_PROJECTIONS.get(found["prji"][4:8], found["prji"][4:8].decode("ascii", "replace"))
        if "prji" in found
        else None,
        eye_views_reversed=bool(stri[4] & 0x08) if stri else None,
    )


_CONTAINERS = {b"moov", b"trak", b"mdia", b"minf", b"stbl", b"vexu", b"eyes", b"cams", b"cmfy", b"proj"}
_VISUAL_SAMPLE_ENTRY_HEADER = 78
"""Bytes of a VisualSampleEntry before its child boxes (ISO/IEC 14496-12 §12.1.3)."""


def _boxes(data: bytes) -> Iterator[tuple[bytes, bytes]]:
    """(type, payload) of the ISOBMFF boxes laid end to end in ``data``."""
    offset = 0
    while offset + 8 <= len(data):
        size, kind = struct.unpack_from(">I4s", data, offset)
        header = 8
        if size == 1 and offset + 16 <= len(data):
            size, header = struct.unpack_from(">Q", data, offset + 8)[0], 16
        elif size == 0:
            size = len(data) - offset
        if size < header:
            return
        yield kind, data[offset + header : offset + size]
        offset += size


def _sample_entry_children(path: Path, max_moov_bytes: int = 64 << 20) -> bytes | None:
    """The child boxes of the first hvc1/hev1 sample entry, reading only the top-level moov box."""
    with open(path, "rb") as handle:
        while True:
            header = handle.read(8)
            if len(header) < 8:
                return None
            size, kind = struct.unpack(">I4s", header)
            if size == 1:
                size = struct.unpack(">Q", handle.read(8))[0] - 8
            if kind == b"moov":
                if size - 8 > max_moov_bytes:
                    return None
                return _find_sample_entry(handle.read(size - 8))
            if size < 8:
                return None
            handle.seek(size - 8, 1)


def _find_sample_entry(moov: bytes) -> bytes | None:
    for kind, payload in _boxes(moov):
        if kind == b"stsd":
            for entry_kind, entry in _boxes(payload[8:]):  # full box header + entry count
                if entry_kind in (b"hvc1", b"hev1"):
                    return entry[_VISUAL_SAMPLE_ENTRY_HEADER:]
        elif kind in _CONTAINERS:
            found = _find_sample_entry(payload)
            if found is not None:
                return found
    return None


def _collect_leaves(data: bytes, found: dict[str, bytes]) -> None:
    for kind, payload in _boxes(data):
        if kind in _CONTAINERS:
            _collect_leaves(payload, found)
        else:
            found.setdefault(kind.decode("latin-1"), payload)


def spatial_metadata(path: Path, first_view: av.VideoFrame | None) -> SpatialMetadata:
    """The boxes' metadata, completed from the first view's Stereo3D side data where the boxes are silent."""
    boxes = read_spatial_boxes(path)
    fields = stereo3d_fields(first_view) if first_view is not None else None
    if fields is None:
        return boxes
    return SpatialMetadata(
        baseline_mm=boxes.baseline_mm if boxes.baseline_mm is not None else (fields["baseline_um"] / 1000.0 or None),
        hfov_deg=boxes.hfov_deg if boxes.hfov_deg is not None else fields["hfov_deg"] or None,
        horizontal_disparity_adjustment_pct=(
            boxes.horizontal_disparity_adjustment_pct
            if boxes.horizontal_disparity_adjustment_pct is not None
            else None
            if fields["disparity_adjustment"] is None
            else 100.0 * fields["disparity_adjustment"]
        ),
        hero_eye=boxes.hero_eye or PRIMARY_EYES.get(fields["primary_eye"]),
        projection=boxes.projection,
        eye_views_reversed=boxes.eye_views_reversed,
    )


def decoded_views(path: Path, log_: DecodeLog) -> Iterator[av.VideoFrame]:
    """Every decoded frame of both views (``view_ids=-1``), in decoder order; errors logged, stream tail tolerated."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        stream.codec_context.options = {"view_ids": "-1"}
        last_pts = None
        where = lambda: f"pts {last_pts}"  # noqa: E731 (read when an error is logged: the last packet's pts)
        for packet, frames in decoded_packets(container, stream, log_, where):
            last_pts = packet.pts if packet.pts is not None else last_pts
            yield from frames or ()


def views_by_instant(frames: Iterable[av.VideoFrame]) -> Iterator[list[av.VideoFrame]]:
    """Frames grouped by pts (the views of one instant), in order; a lone view ends up in a group of one."""
    group: list[av.VideoFrame] = []
    for frame in frames:
        if group and frame.pts != group[0].pts:
            yield group
            group = []
        group.append(frame)
    if group:
        yield group


@dataclass(frozen=True)
class MvhevcSource(StereoSource):
    """An MV-HEVC stream: each DecodedFrame carries the left view in ``frame`` and the right in ``right_frame``."""

    spatial: SpatialMetadata = SpatialMetadata()
    eyes_how: str = "unknown"

    def frames(self, log_: DecodeLog) -> Iterator[DecodedFrame]:
        start_pts: int | None = None
        time_base, fps = 0.0, self.info.fps  # time_base: read only once start_pts is set, with it
        expected = 0
        for views in views_by_instant(decoded_views(self.info.path, log_)):
            if len(views) != 2:
                log_.errors.append(f"{len(views)} view(s) instead of 2 at pts {views[0].pts}; that instant is skipped")
                continue
            left, right, _ = assign_eyes(views, self.spatial.eye_views_reversed)
            if start_pts is None:
                assert left.time_base is not None  # a decoded frame has its packet's (its stream's) time base
                start_pts, time_base = left.pts or 0, float(left.time_base)
            time_s = ((left.pts or 0) - start_pts) * time_base
            index = max(expected, int(round(time_s * fps)))
            if index > expected:
                log_.missing_frames.append((expected, index - 1))
            yield DecodedFrame(index, time_s, left, right)
            expected = index + 1

    @property
    def warnings(self) -> tuple[str, ...]:
        if self.eyes_how != "unknown":
            return ()
        order = (
            "first layer taken as the right eye (--swap-eyes)"
            if self.swap_eyes
            else "first layer taken as the left eye"
        )
        return (
            f"the file says of neither view which eye it is (no Stereo3D view, no vexu/stri box): {order}; "
            "check the eye order and pass --swap-eyes if it is wrong",
        )

    def format_details(self) -> dict:
        return {"eyes_from": self.eyes_how, "spatial": asdict(self.spatial)}


def open_mvhevc(info: VideoInfo, swap_eyes: bool) -> MvhevcSource:
    """An MV-HEVC source: eyes and metadata settled from the first instant's two views."""
    from comfortkit.io.layout import LAYOUTS
    from comfortkit.io.spherical import refuse_projection

    log_ = DecodeLog()
    first = next(views_by_instant(decoded_views(info.path, log_)), [])
    spatial = spatial_metadata(info.path, first[0] if first else None)
    how = assign_eyes(first, spatial.eye_views_reversed)[2] if len(first) == 2 else "unknown"
    field_of_view = None
    if spatial.projection == "half-equirectangular":
        field_of_view = ContentFieldOfView("equirectangular", 180.0, "vexu prji (half-equirectangular)", (90.0, -90.0))
    elif spatial.projection not in (None, "rectilinear"):
        refuse_projection(spatial.projection, info.path)
    elif spatial.hfov_deg:
        field_of_view = ContentFieldOfView("rectilinear", spatial.hfov_deg, "spatial video hfov")
    reason = f"MV-HEVC (multilayer stream; eyes from {how})"
    return MvhevcSource(
        info, LAYOUTS["mv-hevc"], swap_eyes, reason, field_of_view=field_of_view, spatial=spatial, eyes_how=how
    )
