"""What ``pipeline.analyze`` calls: per-frame signals and measures, and the per-shot QC verdicts."""

from __future__ import annotations

from comfortkit.comfort.scoring import ShotScore
from comfortkit.frame_table import FrameTable
from comfortkit.qc.frame import frame_qc
from comfortkit.qc.limits import QCLimits
from comfortkit.qc.motion import EyeSignals, eye_lumas, signals_from_record
from comfortkit.qc.shot import ShotQC, shot_qc
from comfortkit.qc.verdicts import with_qc
from comfortkit.shots import Shot

__all__ = ["EyeSignals", "eye_lumas", "frame_qc", "judge_shots"]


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
