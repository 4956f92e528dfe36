"""All between-the-eyes measures of one analysed frame (run on the matcher's worker thread)."""

from __future__ import annotations

from dataclasses import field
from typing import TYPE_CHECKING

import cv2
import numpy as np

from comfortkit.analysis.statistics import record_class
from comfortkit.disparity import Disparity
from comfortkit.qc.colour import measure_colour
from comfortkit.qc.eye_order import order_votes
from comfortkit.qc.focus import sharpness_ratio
from comfortkit.qc.geometry import measure_geometry

if TYPE_CHECKING:
    from comfortkit.analysis.statistics import Record

COLOUR_STEP = 2
"""Colour and focus are measured on every 2nd pixel of every 2nd row (a quarter of the work)."""


if TYPE_CHECKING:

    class FrameQC(Record):
        reason: str
        colour_fit: tuple

else:
    FrameQC = record_class(
        "FrameQC",
        __name__,
        "qc",
        "Measures of the right eye relative to the left (analysis/statistics.py; see "
        "geometry.py, colour.py, eye_order.py); NaN = not measured, ``reason``: why not.",
        (("reason", str, field(default="")), ("colour_fit", tuple, field(default=()))),
    )  # ColourMatch.colour_fit: 6 numbers, not a frames.csv column


def frame_qc(
    frame: int, left_rgb: np.ndarray, right_rgb: np.ndarray, disparity: Disparity, eye_height_px: int
) -> FrameQC:
    """Geometry from features, colour and focus over matched pixels, eye-order votes; views at the matching width."""
    geometry = measure_geometry(left_rgb, right_rgb, eye_height_px)
    views = colour_views(left_rgb, right_rgb, disparity)
    colour = measure_colour(*views)
    sharpness, focus_reason = (
        sharpness_ratio(*views, colour.matched, geometry.vertical_px, eye_height_px)
        if colour.matched is not None
        else (float("nan"), "")
    )
    votes = order_votes(left_rgb, disparity)
    reason = "; ".join(r for r in (geometry.reason, colour.reason, focus_reason) if r)
    return FrameQC(
        frame=frame,
        vertical_px=geometry.vertical_px,
        vertical_p95_px=geometry.vertical_p95_px,
        roll_deg=geometry.roll_deg,
        scale_pct=geometry.scale_pct,
        keystone=geometry.keystone,
        luma_ratio=colour.luma_ratio,
        colour_delta_e2000=colour.colour_delta_e2000,
        sharpness_ratio=sharpness,
        feature_matches=geometry.inliers,
        order_votes_in=votes[0],
        order_votes_swapped=votes[1],
        reason=reason,
        colour_fit=colour.colour_fit,
    )


def colour_views(
    left_rgb: np.ndarray, right_rgb: np.ndarray, disparity: Disparity, step: int = COLOUR_STEP
) -> tuple[np.ndarray, np.ndarray, Disparity]:
    """The views and the disparity (px at that size) on every ``step``-th pixel of every ``step``-th row."""
    height, width = disparity.px.shape
    size = (width // step, height // step)

    def every(image: np.ndarray) -> np.ndarray:  # nearest at an exact integer factor: image[::step, ::step]
        return cv2.resize(image[: size[1] * step, : size[0] * step], size, interpolation=cv2.INTER_NEAREST)

    coarse = Disparity(every(disparity.px) / step, every(disparity.valid.view(np.uint8)).view(bool))
    return every(left_rgb), every(right_rgb), coarse
