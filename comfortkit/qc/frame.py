"""All between-the-eyes measures of one analysed frame (run on the matcher's worker thread)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import numpy as np

from comfortkit.disparity import Disparity
from comfortkit.qc.colour import measure_colour
from comfortkit.qc.eye_order import order_votes
from comfortkit.qc.geometry import measure_geometry

COLOUR_STEP = 2
"""Colour and focus are measured on every 2nd pixel of every 2nd row (a quarter of the work)."""


@dataclass(frozen=True)
class FrameQC:
    """Measures of the right eye relative to the left (see geometry.py, colour.py, eye_order.py); NaN = not measured."""

    frame: int
    vertical_px: float
    vertical_p95_px: float
    roll_deg: float
    scale_pct: float
    keystone: float
    feature_matches: int
    luma_ratio: float
    colour_delta_e2000: float
    sharpness_ratio: float
    order_votes_in: int
    order_votes_swapped: int
    reason: str = ""
    colour_fit: tuple[float, ...] = ()
    """ColourMatch.colour_fit (6 numbers; not a frames.csv column)."""

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def columns(cls) -> list[str]:
        return [f.name for f in fields(cls) if f.name not in ("frame", "reason", "colour_fit")]


def frame_qc(frame: int, left_rgb: np.ndarray, right_rgb: np.ndarray, disparity: Disparity, eye_height_px: int) -> FrameQC:
    """Geometry from features, colour and focus over matched pixels, eye-order votes; views at the matching width."""
    geometry = measure_geometry(left_rgb, right_rgb, eye_height_px)
    step = COLOUR_STEP
    coarse = Disparity(np.ascontiguousarray(disparity.px[::step, ::step]) / step, np.ascontiguousarray(disparity.valid[::step, ::step]))
    colour = measure_colour(np.ascontiguousarray(left_rgb[::step, ::step]), np.ascontiguousarray(right_rgb[::step, ::step]), coarse)
    votes = order_votes(left_rgb, disparity)
    reason = "; ".join(r for r in (geometry.reason, colour.reason) if r)
    return FrameQC(frame, geometry.vertical_px, geometry.vertical_p95_px, geometry.roll_deg, geometry.scale_pct, geometry.keystone,
                   geometry.inliers, colour.luma_ratio, colour.colour_delta_e2000, colour.sharpness_ratio, *votes, reason,
                   colour.colour_fit)
