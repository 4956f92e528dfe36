"""The per-shot QC verdicts of an analysis: each shot's pooled QC measures judged and joined to its comfort score."""

from __future__ import annotations

from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.shots import Shot
from comfortkit.comfort.scoring import ShotScore
from comfortkit.qc.limits import QCLimits
from comfortkit.qc.motion import signals_from_record
from comfortkit.qc.shot import ShotQC, shot_qc
from comfortkit.qc.verdicts import with_qc


def judge_shots(
    shots: list[Shot],
    scores: list[ShotScore],
    frames: FrameTable,
    eye_signals: dict | None,
    limits: QCLimits,
    eye_height_px: int,
) -> tuple[list[ShotQC], list[ShotScore]]:
    """Pool each shot's QC (``frames`` with QC columns; ``eye_signals``: ``EyeSignals.record()``) and add its
    verdicts.
    """
    signals = signals_from_record(eye_signals) if eye_signals else None
    pooled = [shot_qc(shot, frames.rows(shot.start_frame, shot.end_frame), signals) for shot in shots]
    judged = [with_qc(score, q, limits, eye_height_px) for score, q in zip(scores, pooled, strict=True)]
    return pooled, judged
