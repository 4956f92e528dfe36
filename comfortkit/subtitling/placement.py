"""A depth for every cue from the picture under it, or the depth a file gives it checked against the picture.

Per cue part (a cue is split at the cuts it spans) the scene's front is the largest, over every frame the part is
shown, of the p99 disparity inside its box (measure.py). A placed cue goes ``margin_pct`` in front of that, one depth
for the part; cues less than CLOSE_CUES_S apart are brought forward (never back) so that they differ by at most
``max_jump_pct`` while the budget's front limit allows. A cue whose picture is already in front of the limit still
goes in front of it (a depth conflict is worse than a budget overshoot) and says the ZDP shift that would make room;
with ``move_cues`` it goes to the top of the frame where the picture there fits the budget.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from comfortkit.comfort import BudgetLimits
from comfortkit.comfort.scoring import VERDICTS
from comfortkit.constants import MAX_CUE_JUMP_PCT
from comfortkit.constants import SUBTITLE_MARGIN_PCT as MARGIN_PCT
from comfortkit.subtitling.cues import Box, Cue

CLOSE_CUES_S = 0.5
"""Cues closer than this (s) are read as one passage: their depths are kept close (reading comfort)."""
CONFLICT_TOLERANCE_PCT = 0.1
"""The picture must come this far (%W) in front of a given cue depth before it is a depth conflict: twice the median
p1/p99 error of the default matcher on the ground-truth clips, so noise alone does not fail a cue."""
WINDOW_EDGE = 0.01
"""A box within this fraction of the width of the frame's left or right edge touches the window."""
TOP_MARGIN = 0.05
"""Where --move-cues puts a cue: this fraction of the height below the top (EBU R 95 graphics-safe)."""


@dataclass(frozen=True)
class CueFrames:
    """What the picture does under one cue: its frames (film frame numbers) and, per frame, the p99 disparity (%W)
    in its box and in the same box at the top of the frame (NaN: too few matched pixels)."""

    cue: Cue
    frames: np.ndarray
    front_pct: np.ndarray
    top_front_pct: np.ndarray


@dataclass
class PlacedCue:
    """One part of a cue (the whole cue unless it spans a cut) with its depth per frame (%W, + in front)."""

    cue: Cue
    part: int
    parts: int
    frames: np.ndarray
    fps: float
    box: Box
    front_pct: np.ndarray
    """The picture's p99 disparity in ``box`` per frame (%W)."""
    disparity_pct: np.ndarray
    """The cue's depth per frame (%W): constant for a placed cue, as given (or shifted) otherwise."""
    margin_pct: float
    verdict: str = "ok"
    reasons: list[str] = field(default_factory=list)
    top_front_pct: np.ndarray | None = None
    """The same at the top of the frame (where --move-cues may put the cue), per frame (%W)."""

    @property
    def start_s(self) -> float:
        return max(self.cue.start_s, float(self.frames[0]) / self.fps) if self.part > 1 else self.cue.start_s

    @property
    def end_s(self) -> float:
        return min(self.cue.end_s, float(self.frames[-1] + 1) / self.fps) if self.part < self.parts else self.cue.end_s

    @property
    def scene_front_pct(self) -> float:
        """The front-most of the per-frame p99s (%W); NaN where no frame could be measured."""
        return float(np.nanmax(self.front_pct)) if np.isfinite(self.front_pct).any() else math.nan

    def depth_steps(self) -> list[tuple[float, float, float]]:
        """(begin s, end s, depth %W) runs of constant depth (rounded to 0.001 %W) covering the part."""
        rounded = np.round(self.disparity_pct, 3)
        steps: list[tuple[float, float, float]] = []
        for i, value in enumerate(rounded):
            begin = self.start_s if i == 0 else float(self.frames[i]) / self.fps
            if steps and steps[-1][2] == value:
                continue
            if steps:
                steps[-1] = (steps[-1][0], begin, steps[-1][2])
            steps.append((begin, self.end_s, float(value)))
        return steps

    def flag(self, verdict: str, reason: str) -> None:
        self.reasons.append(reason)
        if VERDICTS.index(verdict) > VERDICTS.index(self.verdict):
            self.verdict = verdict


def split_at_cuts(measured: CueFrames, cut_frames: list[int], fps: float) -> list[PlacedCue]:
    """The cue's parts between the cuts its frames span (depth not yet set: NaN)."""
    cuts = [c for c in cut_frames if measured.frames[0] < c <= measured.frames[-1]]
    bounds = [0, *[int(np.searchsorted(measured.frames, c)) for c in cuts], len(measured.frames)]
    parts = []
    for number, (a, b) in enumerate(zip(bounds, bounds[1:]), start=1):
        part = PlacedCue(
            measured.cue,
            number,
            len(bounds) - 1,
            measured.frames[a:b],
            fps,
            measured.cue.box,
            measured.front_pct[a:b],
            np.full(b - a, math.nan),
            math.nan,
            top_front_pct=measured.top_front_pct[a:b],
        )
        if len(bounds) > 2:
            part.reasons.append(
                f"split at the cut{'s' if len(cuts) > 1 else ''} at frame {', '.join(map(str, cuts))} "
                f"(part {number} of {len(bounds) - 1})"
            )
        parts.append(part)
    return parts


def place(
    measured: list[CueFrames],
    cut_frames: list[int],
    fps: float,
    limits: BudgetLimits,
    margin_pct: float = MARGIN_PCT,
    max_jump_pct: float = MAX_CUE_JUMP_PCT,
    move_cues: bool = False,
    eye_width_px: int | None = None,
) -> list[PlacedCue]:
    """A depth for every cue part: ``margin_pct`` in front of the picture in its box, within the budget's front
    limit where the picture allows, close to its neighbours (see the module); ``eye_width_px`` also states the ZDP
    shift that would make room in px."""
    parts = [part for cue in measured for part in split_at_cuts(cue, cut_frames, fps)]
    front_limit = limits.front_max_pct
    required = []
    for part in parts:
        front = part.scene_front_pct
        if math.isnan(front):
            part.flag("warn", "not measured: too few matched pixels in the box; placed at the screen plane")
            front = -margin_pct
        if front + margin_pct > front_limit and move_cues:
            top = part.top_front_pct
            top_front = float(np.nanmax(top)) if top is not None and np.isfinite(top).any() else math.nan
            if not math.isnan(top_front) and top_front + margin_pct <= front_limit:
                assert top is not None  # finite values were found in it
                part.box, part.front_pct, front = part.box.at_top(TOP_MARGIN), top, top_front
                part.reasons.append(
                    f"moved to the top of the frame: the picture under it comes to {part.scene_front_pct:+.2f} %W "
                    "there, inside the budget"
                )
        required.append(front + margin_pct)
    depth = _within_reach_of_neighbours(parts, required, front_limit, max_jump_pct)
    for part, need, value in zip(parts, required, depth, strict=True):
        part.disparity_pct = np.full(len(part.frames), value)
        part.margin_pct = value - need + margin_pct  # more than asked where raised towards a neighbour
        if need > front_limit:
            shift = need - front_limit
            in_px = f" = {shift * eye_width_px / 100:.1f} px" if eye_width_px else ""
            part.flag(
                "warn",
                f"the picture in the box comes to {need - margin_pct:+.2f} %W, in front of the budget's front limit "
                f"{front_limit:+.2f} %W: the cue is placed in front of it anyway; a ZDP shift Δ of {shift:.2f} %W"
                f"{in_px} would make room",
            )
        if _touches_window(part.box) and value > 0:
            part.flag("warn", "the box touches the frame's edge: in front of the screen it breaks the window")
    _flag_jumps(parts, max_jump_pct, forced=True)
    return parts


def check(
    measured: list[CueFrames],
    cut_frames: list[int],
    fps: float,
    limits: BudgetLimits,
    given_pct: list[np.ndarray],
    max_jump_pct: float = MAX_CUE_JUMP_PCT,
) -> list[PlacedCue]:
    """The depth each cue already has (``given_pct``: per frame of each cue, %W) against the picture in its box:
    a depth conflict fails the cue; a depth outside the budget and jumps between close cues warn."""
    parts = []
    for cue, given in zip(measured, given_pct, strict=True):
        for part in split_at_cuts(cue, cut_frames, fps):
            start = int(np.searchsorted(cue.frames, part.frames[0]))
            part.disparity_pct = given[start : start + len(part.frames)]
            parts.append(part)
    for part in parts:
        margin = part.disparity_pct - part.front_pct
        part.margin_pct = float(np.nanmin(margin)) if np.isfinite(margin).any() else math.nan
        if math.isnan(part.margin_pct):
            part.flag("warn", "not measured: too few matched pixels in the box")
        elif part.margin_pct < -CONFLICT_TOLERANCE_PCT:
            worst = int(np.nanargmin(margin))
            part.flag(
                "fail",
                f"depth conflict: the picture in the box comes {-part.margin_pct:.2f} %W in front of the subtitle "
                f"(frame {int(part.frames[worst])})",
            )
        nearest, farthest = float(part.disparity_pct.max()), float(part.disparity_pct.min())
        if nearest > limits.front_max_pct:
            part.flag(
                "warn",
                f"the cue at {nearest:+.2f} %W is in front of the budget's front limit {limits.front_max_pct:+.2f} %W",
            )
        if farthest < -limits.behind_max_pct:
            part.flag(
                "warn", f"the cue at {farthest:+.2f} %W is behind the budget's limit {-limits.behind_max_pct:+.2f} %W"
            )
    _flag_jumps(parts, max_jump_pct, forced=False)
    return parts


def _within_reach_of_neighbours(
    parts: list[PlacedCue], required: list[float], front_limit: float, max_jump_pct: float
) -> list[float]:
    """Each part's depth: its required depth, raised (to at most the front limit) to within ``max_jump_pct`` of
    its close neighbours' (a forward and a backward pass give the lowest such depths)."""
    depth = list(required)
    close = [_gap_s(a, b) < CLOSE_CUES_S for a, b in zip(parts, parts[1:])]
    for i in range(1, len(parts)):
        if close[i - 1]:
            depth[i] = max(depth[i], min(depth[i - 1] - max_jump_pct, front_limit))
    for i in range(len(parts) - 2, -1, -1):
        if close[i]:
            depth[i] = max(depth[i], min(depth[i + 1] - max_jump_pct, front_limit))
    return depth


def _flag_jumps(parts: list[PlacedCue], max_jump_pct: float, forced: bool) -> None:
    """Warn on a depth change of more than ``max_jump_pct`` between close cues (placed ones: the picture forced it)."""
    for before, after in zip(parts, parts[1:]):
        jump = float(after.disparity_pct[0] - before.disparity_pct[-1])
        if _gap_s(before, after) < CLOSE_CUES_S and abs(jump) > max_jump_pct + 1e-9:
            why = " (the picture forces it)" if forced else ""
            where = (
                "at the cut within the cue"
                if before.cue is after.cue
                else f"from cue {before.cue.number} {_gap_s(before, after):.2f} s before"
            )
            after.flag("warn", f"depth jump of {jump:+.2f} %W {where}{why}, more than {max_jump_pct:.2f} %W")


def _gap_s(before: PlacedCue, after: PlacedCue) -> float:
    return after.start_s - before.end_s


def _touches_window(box: Box) -> bool:
    return box.x < WINDOW_EDGE or box.x + box.w > 1 - WINDOW_EDGE
