"""A shot's between-the-eyes measures, pooled from its analysed frames and its frames' eye signals."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.shots import Shot
from comfortkit.qc.eye_delay import EyeDelay, eye_delay
from comfortkit.qc.eye_order import eye_order
from comfortkit.qc.not_3d import not_3d_frames

MOTION = ("dx_left_px", "dx_right_px", "dy_left_px", "dy_right_px")
NOT_3D_ORDER_SHARE = 0.5
"""In a shot mostly not 3-D (an eye identical, frozen or black) the eye order means nothing and is not judged."""


@dataclass(frozen=True)
class ShotQC:
    """Pooled measures (units as in analysis/statistics.py); ``eyes_swapped`` None = not decided; ``*_se_*``: the
    standard errors of the medians (``median_se``) and of the delay (eye_delay.py), NaN where not known;
    ``feature_matches``: the median inlier count of the geometry fits (geometry.py); ``not_measured``: reasons.
    """

    shot: int
    vertical_px: float
    vertical_se_px: float
    vertical_p95_px: float
    roll_deg: float
    roll_se_deg: float
    scale_pct: float
    scale_se_pct: float
    keystone: float
    feature_matches: float
    luma_ratio: float
    luma_ratio_se: float
    colour_delta_e2000: float
    sharpness_ratio: float
    eyes_swapped: bool | None
    eyes_swapped_confidence: float
    not_3d_share: float
    eye_delay_frames: float
    eye_delay_se_frames: float
    not_measured: tuple[str, ...]


COLUMNS = [name for name in ShotQC.__dataclass_fields__ if name not in ("shot", "not_measured")]
SE_COLUMNS = {
    "vertical_px": "vertical_se_px",
    "roll_deg": "roll_se_deg",
    "scale_pct": "scale_se_pct",
    "luma_ratio": "luma_ratio_se",
}
"""The pooled medians whose standard error is given, and its column."""
MIN_SE_FRAMES = 3
"""Fewer measured frames than this and a median's standard error is not known (NaN)."""


def median_se(values: np.ndarray) -> float:
    """Standard error of the median of a shot's per-frame values (matched frames, not held ones): sqrt(pi/2) x the
    robust sigma (1.4826 MAD) / sqrt(n) (normal errors; Kenney & Keeping 1962); NaN for fewer than MIN_SE_FRAMES."""
    values = values[np.isfinite(values)]
    if len(values) < MIN_SE_FRAMES:
        return float("nan")
    mad = float(np.median(np.abs(values - np.median(values))))
    return math.sqrt(math.pi / 2) * 1.4826 * mad / math.sqrt(len(values))


def shot_qc(shot: Shot, frames: FrameTable, signals: dict[str, np.ndarray] | None) -> ShotQC:
    """Pool a shot (``frames``: its analysed frames, with QC): the frame measures as declared in statistics.py
    (medians), eye order from the summed votes, not-3D and delay from the signals."""
    pooled = frames.pooled()
    missing: list[str] = []
    for group, name, topic in (
        ("geometry (vertical, roll, scale)", "vertical_px", "feature"),
        ("colour and focus", "luma_ratio", "pixels"),
        ("focus", "sharpness_ratio", "focus"),
    ):
        if not math.isfinite(pooled[name]) and not (
            name == "sharpness_ratio" and not math.isfinite(pooled["luma_ratio"])
        ):
            assert frames.qc_reasons is not None  # a table with QC columns (pooled above) has their reasons
            commonest = Counter(
                r for reason in frames.qc_reasons for r in reason.split("; ") if topic in r
            ).most_common(1)
            missing.append(f"{group}: {commonest[0][0] if commonest else 'no analysed frame'}")
    not_3d_share, delay = float("nan"), EyeDelay(float("nan"), float("nan"))
    if signals is not None:
        inside = (signals["frames"] >= shot.start_frame) & (signals["frames"] <= shot.end_frame)
        shot_signals = {k: v[inside] for k, v in signals.items()}
        first = shot_signals["frames"] == shot.start_frame  # motion across the cut is not this shot's
        for name in (*MOTION, "change_left", "change_right"):
            shot_signals[name] = np.where(first, np.nan, shot_signals[name])
        if inside.any():
            extent_pct = np.fmax(np.abs(frames.disp_p1_pct), np.abs(frames.disp_p99_pct))
            faults = not_3d_frames(shot_signals, (np.asarray(frames.frame), extent_pct))
            not_3d_share = float(faults["not_3d"].mean())
            for name in MOTION:  # a still eye's frame (e.g. one a delay correction repeats) has no timing
                shot_signals[name] = np.where(faults["still"], np.nan, shot_signals[name])
        delay = eye_delay(
            np.stack([shot_signals["dx_left_px"], shot_signals["dy_left_px"]], axis=1),
            np.stack([shot_signals["dx_right_px"], shot_signals["dy_right_px"]], axis=1),
        )
        if delay.reason:
            missing.append(f"eye delay: {delay.reason}")
    if not_3d_share > NOT_3D_ORDER_SHARE:
        swapped, confidence, why = None, float("nan"), f"not judged in a shot {100 * not_3d_share:.0f} % not 3-D"
    else:
        # summed counts: _pool gives a sum pool's ints
        swapped, confidence, why = eye_order(int(pooled["order_votes_in"]), int(pooled["order_votes_swapped"]))
    if why:
        missing.append(f"eye order: {why}")
    shown = {name: pooled[name] for name in COLUMNS if name in pooled}
    matched = ~frames.held()  # held rows repeat a matched frame's measures
    inliers = frames.columns["feature_matches"][matched & np.isfinite(frames.vertical_px)]
    shown["feature_matches"] = float(np.median(inliers)) if len(inliers) else float("nan")
    for name, se in SE_COLUMNS.items():
        shown[se] = median_se(frames.columns[name][matched])
    return ShotQC(
        shot.shot,
        **shown,
        eyes_swapped=swapped,
        eyes_swapped_confidence=confidence,
        not_3d_share=not_3d_share,
        eye_delay_frames=delay.frames,
        eye_delay_se_frames=delay.se_frames,
        not_measured=tuple(missing),
    )
