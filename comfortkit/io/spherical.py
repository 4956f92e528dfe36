"""VR180/360 video: the spherical projection FFmpeg parses (``sv3d``/``proj``, ``st3d``), and latitude handling.

FFmpeg puts the projection on each frame as AVSphericalMapping side data (libavutil/spherical.h);
the stereo packing (``st3d``) arrives as AVStereo3D and is read with the other packings (video.py).

Equirectangular latitude handling (what ``analyze`` does to a matched frame before its statistics):

- **scale**: a pixel at latitude φ spans ``cos φ`` of the longitude step, so a disparity of ``d`` px
  there subtends ``d (H/N) cos φ`` degrees; each row's disparity is multiplied by ``cos φ`` so that
  %W stays degrees / H, the unit the headset display converts exactly.
- **mask**: rows beyond ±60° latitude are left out of the statistics. They are a third of the rows
  but 13 % of the sphere (``1 - sin 60°``), omnidirectional stereo fades there by construction,
  and the 1/cos φ stretch makes matching noisy, so without the mask they dominate the percentiles.
  Masking (rather than weighting by ``cos φ``) keeps every statistic a plain percentile of real pixels.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import av
import av.sidedata.sidedata
import numpy as np

from comfortkit.disparity import Disparity
from comfortkit.display import ContentFieldOfView
from comfortkit.errors import UserError
from comfortkit.io.video import first_frame

POLE_MASK_LATITUDE_DEG = 60.0
"""Rows further from the equator than this are masked out of the statistics."""
LATITUDE_BANDS_DEG = ((-90.0, -60.0), (-60.0, -30.0), (-30.0, 0.0), (0.0, 30.0), (30.0, 60.0), (60.0, 90.0))
"""Latitude bands reported per frame (south to north)."""
_MAPPING = struct.Struct("<iiiiIIII")
"""AVSphericalMapping: projection, yaw, pitch, roll (16.16 deg), bounds left/top/right/bottom (0.32 fractions)."""
_JUDGED = {0: "equirectangular", 2: "equirectangular (tile)", 3: "half-equirectangular", 4: "rectilinear"}
_REFUSED = {1: "cubemap", 5: "fisheye", 6: "parametric immersive"}
"""AVSphericalProjection values comfortkit cannot judge without unwarping the view."""


def refuse_projection(name: str, path: Path) -> None:
    raise UserError(
        f"'{path}' is {name} video: its disparity is not horizontal in the frame, and comfortkit does not "
        "unwarp it; convert it to equirectangular first."
    )


def spherical_field_of_view(path: Path) -> ContentFieldOfView | None:
    """The field of view of one eye from the first frame's spherical side data; None for flat video.

    Cubemap, fisheye and parametric-immersive projections are refused with a UserError (mesh
    projections, ``mshp``, are not parsed by FFmpeg and come through as no projection at all).
    """
    frame = first_frame(path).frame
    if frame is None:
        return None
    side_data = frame.side_data.get(av.sidedata.sidedata.Type.SPHERICAL)
    if side_data is None or side_data.buffer_size < _MAPPING.size:
        return None
    projection, _, _, _, left, top, right, bottom = _MAPPING.unpack_from(bytes(side_data))
    if projection in _REFUSED:
        refuse_projection(_REFUSED[projection], path)
    if projection not in _JUDGED:
        raise UserError(f"'{path}' declares spherical projection {projection}, which comfortkit does not know.")
    origin = f"spherical metadata ({_JUDGED[projection]})"
    if projection == 4:
        return None  # flat: no field of view in the mapping
    if projection == 3:
        return ContentFieldOfView("equirectangular", 180.0, origin, (90.0, -90.0))
    fraction = 2.0**-32
    hfov = 360.0 * (1.0 - (left + right) * fraction)
    return ContentFieldOfView(
        "equirectangular", hfov, origin, (90.0 - 180.0 * top * fraction, -90.0 + 180.0 * bottom * fraction)
    )


def latitude_range(field_of_view: ContentFieldOfView | None) -> tuple[float, float] | None:
    """(top, bottom) latitude (deg) of equirectangular views, None for flat ones."""
    if field_of_view is None or field_of_view.projection != "equirectangular":
        return None
    return field_of_view.latitude_range_deg


def row_latitudes_deg(height_px: int, latitude_range_deg: tuple[float, float]) -> np.ndarray:
    """Latitude (deg) of each row's centre, top row first."""
    top, bottom = latitude_range_deg
    return top + (np.arange(height_px) + 0.5) * (bottom - top) / height_px


def latitude_scaled(disparity: Disparity, latitude_range_deg: tuple[float, float]) -> Disparity:
    """Each row's disparity times ``cos φ``: px at the equator's scale (degrees = %W / 100 * hfov)."""
    cos = np.cos(np.radians(row_latitudes_deg(disparity.px.shape[0], latitude_range_deg))).astype(np.float32)
    return Disparity(disparity.px * cos[:, None], disparity.valid)


def poles_masked(disparity: Disparity, latitude_range_deg: tuple[float, float]) -> Disparity:
    """``disparity`` with rows beyond ±POLE_MASK_LATITUDE_DEG marked invalid."""
    keep = np.abs(row_latitudes_deg(disparity.px.shape[0], latitude_range_deg)) <= POLE_MASK_LATITUDE_DEG
    return Disparity(disparity.px, disparity.valid & keep[:, None])


def latitude_band_percentiles(
    disparity_pct: np.ndarray, latitude_range_deg: tuple[float, float], percentiles: tuple[float, ...] = (1, 99)
) -> dict[str, float]:
    """Per latitude band, percentiles (%W) of a disparity map (NaN = invalid): ``lat_S_N_pP_pct`` keys."""
    latitudes = row_latitudes_deg(disparity_pct.shape[0], latitude_range_deg)
    out = {}
    for south, north in LATITUDE_BANDS_DEG:
        rows = (latitudes >= south) & (latitudes < north) if north < 90 else (latitudes >= south)
        values = disparity_pct[rows]
        values = values[np.isfinite(values)]
        for p in percentiles:
            out[f"lat_{band_name(south, north)}_p{p}_pct"] = (
                float(np.percentile(values, p)) if values.size else math.nan
            )
    return out


def band_name(south: float, north: float) -> str:
    """``s90_s60``, ``s30_n0``, ``n30_n60``...: a latitude band as a column-name fragment."""
    word = lambda v: f"{'s' if v < 0 else 'n'}{abs(int(v))}"  # noqa: E731
    return f"{word(south)}_{word(north)}"
