"""What ``pipeline.analyze`` calls: per-frame signals and measures, and the per-shot QC verdicts."""

from __future__ import annotations

from bisect import bisect_left, bisect_right

from comfortkit.comfort.scoring import ShotScore
from comfortkit.qc.frame import FrameQC, frame_qc
from comfortkit.qc.limits import QCLimits
from comfortkit.qc.motion import EyeSignals, eye_lumas, signals_from_record
from comfortkit.qc.shot import ShotQC, shot_qc
from comfortkit.qc.verdicts import with_qc
from comfortkit.shots import Shot

__all__ = ["EyeSignals", "eye_lumas", "frame_qc", "judge_shots"]


def judge_shots(shots: list[Shot], scores: list[ShotScore], frames: list[FrameQC | None], decode: dict, limits: QCLimits,
                eye_height_px: int) -> tuple[list[FrameQC], list[ShotQC], list[ShotScore]]:
    """Pool each shot's QC (``frames`` in analysed-frame order, None where a frame has none) and add its verdicts."""
    known = sorted((f for f in frames if f is not None), key=lambda f: f.frame)
    indices = [f.frame for f in known]
    record = decode.get("eye_signals")
    signals = signals_from_record(record) if record else None
    pooled = [shot_qc(shot, known[bisect_left(indices, shot.start_frame) : bisect_right(indices, shot.end_frame)], signals) for shot in shots]
    judged = [with_qc(score, q, limits, eye_height_px) for score, q in zip(scores, pooled)]
    return known, pooled, judged
