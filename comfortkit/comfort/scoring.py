"""Per-shot scores: pooled percentiles, worst frame, depth jump at the cut, verdict and reasons.

Verdicts: ``fail`` when the shot's pooled p1/p99 break the budget (or anything diverges),
``warn`` for brief excursions of single frames, window violations and large depth jumps at
the cut (ITU-R BT.2160-2 §4.2), ``ok`` otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, fields

import numpy as np

from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.shots import Shot
from comfortkit.comfort.budget import BudgetLimits
from comfortkit.constants import MAX_JUMP_PCT
from comfortkit.display import Display

TOLERANCE_PCT = 0.05
"""Excess below this (%W) is measurement noise, not a violation."""
WINDOW_VIOLATION_WARN_SHARE = 0.05
"""A frame-edge band with more than 5 % of its pixels in front of the screen violates the window."""
BRIEF_MAX_FRAME_SHARE = 0.25
"""Excursions in at most a quarter of a shot's analysed frames count as brief."""
VERDICTS = ("ok", "warn", "fail")
"""Verdicts from best to worst."""
RANGE_EDGE_WARN_SHARE = 0.01
"""More than 1 % of a frame's valid pixels at the search range's edge: the range probably cut content off."""


@dataclass(frozen=True)
class ShotScore:
    """A shot's comfort: disparities in %W, angles in degrees, shares in 0..1."""

    shot: int
    start_frame: int
    end_frame: int
    start_s: float
    end_s: float
    analysed_frames: int
    disp_p1_pct: float
    disp_p5_pct: float
    disp_p50_pct: float
    disp_p95_pct: float
    disp_p99_pct: float
    angle_p1_deg: float
    angle_p99_deg: float
    behind_share: float
    valid_share: float
    divergent_share: float
    jump_pct: float
    worst_frame: int
    verdict: str
    reasons: tuple[str, ...]
    """What made the verdict: ``warn: …`` / ``fail: …``, each naming measure, value and limit."""
    notes: tuple[str, ...] = ()
    """What changes no verdict: measures not made (and why), values too unsure to judge."""


_NAMES = tuple(f.name for f in fields(ShotScore))
MEASURES = _NAMES[_NAMES.index("analysed_frames") + 1 : _NAMES.index("worst_frame")]
"""The ShotScore fields measured from the frames (disp_p1_pct … jump_pct)."""


def score_shot(
    shot: Shot,
    frames: FrameTable,
    previous: FrameTable | None,
    limits: BudgetLimits,
    display: Display,
    fps: float,
    max_jump_pct: float = MAX_JUMP_PCT,
) -> ShotScore:
    """Score one shot from its analysed frames (``previous``: the frames of the shot before, if any)."""
    usable = frames.usable()
    if not usable.any():
        unmeasured = dict.fromkeys(MEASURES, float("nan")) | {"valid_share": 0.0}
        reason = "no analysed frame with enough valid disparity: not scored"
        return _score(shot, fps, len(frames), unmeasured, shot.start_frame, "warn", [reason])
    pooled = frames.pooled()
    p1, p99 = pooled["disp_p1_pct"], pooled["disp_p99_pct"]
    previous_p50 = previous.disp_p50_pct[previous.usable()] if previous is not None else np.empty(0)
    jump = frames.disp_p50_pct[usable][0] - previous_p50[-1] if previous_p50.size else 0.0

    reasons: list[str] = []
    verdict = VERDICTS[0]

    def flag(level: str, text: str) -> None:
        nonlocal verdict
        reasons.append(f"{level}: {text}")
        verdict = max(verdict, level, key=VERDICTS.index)

    if p1 < -display.divergence_pct:
        flag(
            "fail",
            f"divergence: behind {-p1:.2f} %W exceeds the eye separation "
            f"({display.divergence_pct:.2f} %W on {display.name})",
        )
    _check_side(
        flag, limits, "front", p99, list(frames.disp_p99_pct[usable]), limits.front_max_pct, limits.brief_front_max_pct
    )
    _check_side(
        flag,
        limits,
        "behind",
        -p1,
        list(-frames.disp_p1_pct[usable]),
        limits.behind_max_pct,
        limits.brief_behind_max_pct,
    )
    if p99 - p1 > limits.total_max_pct + TOLERANCE_PCT:
        flag(
            "fail",
            f"{limits.rule}: total range {p99 - p1:.2f} %W > {limits.total_max_pct:.2f} %W "
            f"(+{p99 - p1 - limits.total_max_pct:.2f})",
        )
    for side in ("left", "right"):
        share = pooled[f"window_{side}_share"]
        if share > WINDOW_VIOLATION_WARN_SHARE:
            flag(
                "warn",
                f"window violation at the {side} edge: up to {100 * share:.0f} % of the edge in front of the screen",
            )
    at_edge = pooled["range_edge_share"]
    if at_edge > RANGE_EDGE_WARN_SHARE:
        flag(
            "warn",
            f"content reaches the edge of the matcher's search range in up to {100 * at_edge:.0f} % of the pixels: "
            "it may lie further out, and the extremes are then under-reported",
        )
    if previous_p50.size and abs(jump) > max_jump_pct:
        flag("warn", f"depth jump at the cut: median moves {jump:+.2f} %W (limit {max_jump_pct:.2f} %W)")

    front, behind = frames.disp_p99_pct[usable], -frames.disp_p1_pct[usable]
    worst = max(
        range(len(front)), key=lambda i: max(front[i] - limits.front_max_pct, behind[i] - limits.behind_max_pct)
    )
    measures = {name: pooled[name] for name in MEASURES if name in pooled} | {"jump_pct": float(jump)}
    measures |= {f"angle_{p}_deg": float(display.parallax_angle_deg(pooled[f"disp_{p}_pct"])) for p in ("p1", "p99")}
    return _score(shot, fps, len(frames), measures, int(frames.frame[usable][worst]), verdict, reasons)


def _score(
    shot: Shot, fps: float, analysed_frames: int, measures: dict, worst_frame: int, verdict: str, reasons: list[str]
) -> ShotScore:
    """The ShotScore of ``shot`` with its MEASURES (name -> value)."""
    return ShotScore(
        shot=shot.shot,
        start_frame=shot.start_frame,
        end_frame=shot.end_frame,
        start_s=shot.start_frame / fps,
        end_s=(shot.end_frame + 1) / fps,
        analysed_frames=analysed_frames,
        **measures,
        worst_frame=worst_frame,
        verdict=verdict,
        reasons=tuple(reasons),
    )


def worst_verdict(verdicts: Iterable[str]) -> str:
    """The worst of some verdicts ('ok' for none)."""
    return max(verdicts, key=VERDICTS.index, default=VERDICTS[0])


def _check_side(
    flag: Callable[[str, str], None],
    limits: BudgetLimits,
    side: str,
    pooled_pct: float,
    frame_pcts: list[float],
    limit_pct: float,
    brief_limit_pct: float | None,
) -> None:
    """Fail on a sustained excess; warn on brief excursions of a few frames.

    Brief: at most BRIEF_MAX_FRAME_SHARE of the analysed frames exceed the limit, each within the
    rule's brief-excursion limit (Sky) or, for rules without one, with the pooled value inside.
    """
    if not math.isfinite(limit_pct):
        return
    worst_pct = max(frame_pcts)
    over_share = float(np.mean([v > limit_pct + TOLERANCE_PCT for v in frame_pcts]))
    if over_share == 0 and pooled_pct <= limit_pct + TOLERANCE_PCT:
        return
    brief = over_share <= BRIEF_MAX_FRAME_SHARE and (
        worst_pct <= brief_limit_pct + TOLERANCE_PCT
        if brief_limit_pct is not None
        else pooled_pct <= limit_pct + TOLERANCE_PCT
    )
    if brief:
        flag(
            "warn",
            f"{limits.rule}: brief excursion, {100 * over_share:.0f} % of frames reach {side} "
            f"{worst_pct:.2f} %W > {limit_pct:.2f} %W",
        )
    else:
        flag("fail", f"{limits.rule}: {side} {pooled_pct:.2f} %W > {limit_pct:.2f} %W (+{pooled_pct - limit_pct:.2f})")
