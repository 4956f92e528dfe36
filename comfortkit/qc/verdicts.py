"""QC verdicts of a shot: each measure against its limit, reasons naming measure, value and limit, MovieLabs terms.

MovieLabs' QC vocabulary (3D category: CONVERGENCE-DISTANCE, CONVERGENCE-PLACEMENT, FORMAT,
FRAME-VIOLATION, GHOSTING, NOT-3D, SWAPPED-EYES, TIMED-TEXT, OTHER; docs/science.md §8) has no term for
rig geometry, colour or timing errors: those are OTHER.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import replace

from comfortkit.comfort.scoring import ShotScore, worst_verdict
from comfortkit.qc.eye_delay import SURE_Z, is_sure_beyond
from comfortkit.qc.limits import FAIL_FACTOR, NOT_3D_FAIL_SHARE, QCLimits
from comfortkit.qc.shot import ShotQC

TERM_OF_REASON = (
    ("swapped eyes", "SWAPPED-EYES"),
    ("not 3-D", "NOT-3D"),
    ("window violation", "FRAME-VIOLATION"),
    ("depth jump at the cut", "CONVERGENCE-PLACEMENT"),
    ("%W", "CONVERGENCE-DISTANCE"),
    ("divergence", "CONVERGENCE-DISTANCE"),
    ("vertical offset", "OTHER"),
    ("roll", "OTHER"),
    ("scale", "OTHER"),
    ("luma ratio", "OTHER"),
    ("CIEDE2000", "OTHER"),
    ("sharpness ratio", "OTHER"),
    ("eye delay", "OTHER"),
)
"""First matching phrase of a reason → its MovieLabs QC term."""


QC_PHRASES = (
    "vertical offset",
    "roll",
    "scale",
    "luma ratio",
    "CIEDE2000",
    "sharpness ratio",
    "eye delay",
    "swapped eyes",
    "not 3-D",
    "geometry (",
    "colour and focus",
    "eye order",
)
"""Phrases that mark a reason as one of this package's (qc_reasons writes them)."""


def is_qc_reason(reason: str) -> bool:
    return any(phrase in reason for phrase in QC_PHRASES)


def qc_reasons(qc: ShotQC, limits: QCLimits, eye_height_px: int) -> tuple[list[str], list[str]]:
    """(``level: text`` reasons of a shot's QC measures, notes that change no verdict: ``not measured: …`` and
    values too unsure to judge)."""
    reasons: list[str] = []
    notes: list[str] = []

    def against(
        measure: str, value: float, excess: float, limit: float, unit: str, shown: str, se: float = math.nan
    ) -> None:
        """``excess`` (>= 0) is compared with ``limit``: warn past it, fail past FAIL_FACTOR x it, each only when
        past it by SURE_Z standard errors ``se`` (where known); closer than that, a note."""
        if not math.isfinite(value) or excess <= limit:
            return
        margin = SURE_Z * se if math.isfinite(se) else 0.0
        text = f"{measure} {shown} {unit}".replace("  ", " ").rstrip()
        if excess - margin <= limit:
            notes.append(f"{text} ± {se:.2f}: too close to the limit {limit:.2f} {unit} to judge".rstrip())
            return
        level = "fail" if excess - margin > FAIL_FACTOR * limit else "warn"
        reasons.append(f"{level}: {text} beyond the limit {limit:.2f} {unit}".rstrip())

    vertical_limit = limits.vertical_limit_px(eye_height_px)
    against(
        "vertical offset",
        qc.vertical_px,
        abs(qc.vertical_px),
        vertical_limit,
        "px",
        f"{qc.vertical_px:+.2f}",
        qc.vertical_se_px,
    )
    against("roll", qc.roll_deg, abs(qc.roll_deg), limits.roll_max_deg, "deg", f"{qc.roll_deg:+.2f}", qc.roll_se_deg)
    against(
        "scale", qc.scale_pct, abs(qc.scale_pct), limits.scale_max_pct, "%", f"{qc.scale_pct:+.2f}", qc.scale_se_pct
    )
    against(
        "luma ratio",
        qc.luma_ratio,
        abs(qc.luma_ratio - 1.0),
        limits.luma_ratio_tolerance,
        "",
        f"{qc.luma_ratio:.3f} (off by {abs(qc.luma_ratio - 1):.3f})",
        qc.luma_ratio_se,
    )
    against(
        "colour difference CIEDE2000",
        qc.colour_delta_e2000,
        qc.colour_delta_e2000,
        limits.delta_e_max,
        "",
        f"{qc.colour_delta_e2000:.2f}",
    )
    if math.isfinite(qc.sharpness_ratio) and qc.sharpness_ratio > 0:
        ratio = qc.sharpness_ratio
        softer, kept = ("right", ratio) if ratio < 1 else ("left", 1.0 / ratio)
        against(
            "sharpness ratio",
            ratio,
            1.0 - kept,
            limits.sharpness_ratio_tolerance,
            "",
            f"{ratio:.2f} (the {softer} eye softer by {1 - kept:.2f})",
        )
    delay, delay_se, delay_limit = qc.eye_delay_frames, qc.eye_delay_se_frames, limits.eye_delay_max_frames
    if is_sure_beyond(delay, delay_se, delay_limit):
        side = "right" if delay > 0 else "left"
        reasons.append(
            f"fail: eye delay {delay:+.2f} ± {delay_se:.2f} frames ({side} eye late) beyond the limit "
            f"{delay_limit:.2f} frames"
        )
    elif math.isfinite(delay) and abs(delay) > delay_limit:
        notes.append(
            f"eye delay {delay:+.2f} ± {delay_se:.2f} frames: too close to the limit {delay_limit:.2f} frames to judge"
        )
    if qc.eyes_swapped:
        reasons.append(
            f"fail: swapped eyes (confidence {qc.eyes_swapped_confidence:.2f}, from the half-occlusions at depth edges)"
        )
    if math.isfinite(qc.not_3d_share) and qc.not_3d_share > NOT_3D_FAIL_SHARE:
        reasons.append(
            f"fail: not 3-D in {100 * qc.not_3d_share:.0f} % of the frames (an eye identical, frozen or black; "
            f"limit {100 * NOT_3D_FAIL_SHARE:.0f} %)"
        )
    notes += [f"not measured: {text}" for text in qc.not_measured]
    return reasons, notes


def with_qc(score: ShotScore, qc: ShotQC, limits: QCLimits, eye_height_px: int) -> ShotScore:
    """``score`` with the QC reasons and notes added and its verdict the worse of both."""
    reasons, notes = qc_reasons(qc, limits, eye_height_px)
    levels = [r.split(":", 1)[0] for r in reasons]
    return replace(
        score,
        verdict=worst_verdict([score.verdict, *levels]),
        reasons=score.reasons + tuple(reasons),
        notes=score.notes + tuple(notes),
    )


def qc_terms(reasons: Iterable[str]) -> str:
    """The MovieLabs terms of the verdict-changing reasons, each once, joined with ';'."""
    terms: list[str] = []
    for reason in reasons:
        term = next((t for phrase, t in TERM_OF_REASON if phrase in reason), "OTHER")
        if term not in terms:
            terms.append(term)
    return ";".join(terms)
