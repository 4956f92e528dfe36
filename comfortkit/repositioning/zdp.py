"""ZDP trajectory: a smooth per-shot shift Δ_t (px at the per-eye width N) that keeps every frame in budget.

Convention (docs/science.md §1, §6): ``d_new = d_old - Δ``; Δ > 0 pushes the scene behind the screen.
One L1 linear programme (scipy HiGHS) over all analysed frames:

- bounds ``hi_t - B_front <= Δ_t <= lo_t + B_behind`` with slack (weighted far above everything
  else, so they hold wherever they can); a frame whose range is wider than the budget is
  *infeasible* and its slack, the violation, is minimised;
- within a shot: L1 penalties on the 1st/2nd/3rd differences (Grundmann, Kwatra & Essa,
  CVPR 2011: weights 10/1/100) and a hard speed limit ``|Δ_{k+1} - Δ_k| <= v * gap``;
- across a cut: no smoothness, but the after-shift median jump is held within the recipe limit
  (soft, weighted below the bounds; ITU-R BT.2160-2 §4.2);
- a placement goal: least shift (``fit``), a percentile on the screen plane (``median``,
  ``percentile``), or nothing in front (``behind``: fit with a front limit of 0).

With crop-and-rescale edges every disparity is scaled by ``s = N / (N - c)``, where c is the
shot's crop (its largest |Δ|, so the zoom is constant within a shot); the bounds are divided by
s and the programme is solved again until c settles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import sparse
from scipy.optimize import linprog

from comfortkit.errors import UserError

GOALS = ("fit", "median", "percentile", "behind")
EDGE_MODES = ("black", "crop")
CROP_PASSES = 4
"""Re-solves in crop mode: the crop of each shot settles to well under 0.01 px within these."""


@dataclass(frozen=True)
class TrajectorySettings:
    """Budget and optimiser settings, in %W of the per-eye width unless the name says otherwise."""

    front_max_pct: float
    behind_max_pct: float
    total_max_pct: float = math.inf
    margin_pct: float = 0.1
    goal: str = "fit"
    max_speed_pct_per_s: float = 0.5
    max_cut_jump_pct: float = 1.0
    ease_in_frames: int = 0
    smooth_weights: tuple[float, float, float] = (10.0, 1.0, 100.0)
    goal_weight: float = 1.0
    edge: str = "black"

    def __post_init__(self) -> None:
        if self.goal not in GOALS:
            raise UserError(f"Placement goal '{self.goal}' is unknown; choose one of: {', '.join(GOALS)}.")
        if self.edge not in EDGE_MODES:
            raise UserError(f"Edge mode '{self.edge}' is unknown; choose one of: {', '.join(EDGE_MODES)}.")

    @property
    def front_limit_pct(self) -> float:
        """The front limit the optimiser works to: 0 for the ``behind`` goal."""
        return 0.0 if self.goal == "behind" else self.front_max_pct


@dataclass(frozen=True)
class TrajectoryInput:
    """Analysed frames (one entry each) and the video they come from.

    ``lo_px``/``hi_px`` are the robust range (p1/p99) and ``target_px`` the disparity the goal
    puts on the screen plane (the median, or the recipe's percentile), all px at ``eye_width_px``.
    ``shot_start_frames``: first frame of every shot, in order (default: each shot's first
    analysed frame).
    """

    frame: np.ndarray
    shot: np.ndarray
    lo_px: np.ndarray
    hi_px: np.ndarray
    median_px: np.ndarray
    frame_count: int
    fps: float
    eye_width_px: int
    target_px: np.ndarray | None = None
    shot_start_frames: np.ndarray | None = None


@dataclass(frozen=True)
class Trajectory:
    """The plan. Per video frame: ``shift_px`` (Δ), ``crop_px`` (c, 0 with black edges), ``shot``.

    Per analysed frame (``sample_*``): the range after the shift and scale, whether the range
    fits the budget at all (``feasible``), how much wider it is (``excess_px``) and how far the
    planned frame is outside the budget (``violation_px``, 0 when inside).
    """

    eye_width_px: int
    fps: float
    shot: np.ndarray
    shift_px: np.ndarray
    crop_px: np.ndarray
    sample_frame: np.ndarray
    sample_shot: np.ndarray
    lo_before_px: np.ndarray
    hi_before_px: np.ndarray
    lo_after_px: np.ndarray
    hi_after_px: np.ndarray
    median_before_px: np.ndarray
    median_after_px: np.ndarray
    feasible: np.ndarray
    excess_px: np.ndarray
    violation_px: np.ndarray


def disparity_scale(crop_px: npt.ArrayLike, eye_width_px: int) -> np.ndarray:
    """Factor crop-and-rescale applies to every disparity: ``N / (N - c)`` (docs/science.md §6)."""
    return eye_width_px / (eye_width_px - np.asarray(crop_px, dtype=np.float64))


def plan_trajectory(data: TrajectoryInput, settings: TrajectorySettings) -> Trajectory:
    """Solve for Δ at the analysed frames, then interpolate it to every frame of the video."""
    n = len(data.frame)
    if n == 0:
        raise UserError("No analysed frame to plan a ZDP shift from; analyse with a higher --analysis-fps.")
    order = np.argsort(data.frame, kind="stable")
    if not np.array_equal(order, np.arange(n)):
        raise ValueError("analysed frames must be sorted")
    n_px = data.eye_width_px
    pct = n_px / 100.0
    shot_scale = {int(s): 1.0 for s in np.unique(data.shot)}
    for _ in range(CROP_PASSES if settings.edge == "crop" else 1):
        scale = np.array([shot_scale[int(s)] for s in data.shot])
        shift = _solve(data, settings, scale)
        if settings.edge != "crop":
            break
        crops = {s: float(np.abs(shift[data.shot == s]).max()) for s in shot_scale}
        settled = all(abs(disparity_scale(crops[s], n_px) - shot_scale[s]) < 1e-6 for s in shot_scale)
        shot_scale = {s: float(disparity_scale(crops[s], n_px)) for s in shot_scale}
        if settled:
            break
    crop_by_shot = {s: n_px - n_px / shot_scale[s] for s in shot_scale}  # 0 with black edges
    scale = disparity_scale(np.array([crop_by_shot[int(s)] for s in data.shot]), n_px)

    frame_shot = _frame_shots(data)
    all_shift = _interpolate(data, shift, frame_shot)
    crop = np.array([crop_by_shot.get(int(s), 0.0) for s in frame_shot])

    lo_after, hi_after = (data.lo_px - shift) * scale, (data.hi_px - shift) * scale
    front, behind = settings.front_limit_pct * pct, settings.behind_max_pct * pct
    total = min(settings.total_max_pct * pct, front + behind)
    excess = np.maximum(0.0, (data.hi_px - data.lo_px) * scale - total)
    violation = np.maximum(0.0, hi_after - front) + np.maximum(0.0, -behind - lo_after)
    return Trajectory(
        n_px,
        data.fps,
        frame_shot,
        all_shift,
        crop,
        data.frame,
        data.shot,
        data.lo_px,
        data.hi_px,
        lo_after,
        hi_after,
        data.median_px,
        (data.median_px - shift) * scale,
        excess <= 1e-9,
        excess,
        violation,
    )


def _solve(data: TrajectoryInput, settings: TrajectorySettings, scale: np.ndarray) -> np.ndarray:
    """One LP: Δ at the analysed frames for disparity scales ``scale`` (1 unless cropping)."""
    n = len(data.frame)
    pct = data.eye_width_px / 100.0
    front = settings.front_limit_pct * pct / scale
    behind = settings.behind_max_pct * pct / scale
    room = front + behind - (data.hi_px - data.lo_px)
    margin = np.clip(room / 2.0, 0.0, settings.margin_pct * pct / scale)  # a margin never makes a frame infeasible
    front, behind = front - margin, behind - margin
    differences, spans = _differences(data.frame, data.shot)
    per_sample = _frames_per_sample(data)  # goal and smoothness count per video frame, whatever the analysis rate
    eye = sparse.identity(n, format="csr")
    w_goal = settings.goal_weight
    # a cut jump outweighs moving a whole shot; a bound outweighs any jump and any smoothness
    frames_per_shot = np.bincount(np.unique(data.shot, return_inverse=True)[1], weights=per_sample).max()
    w_jump = 10.0 * (frames_per_shot * w_goal + 8.0 * sum(settings.smooth_weights))
    w_bound = 10.0 * w_jump

    blocks = _Blocks(n)
    # an infeasible frame overflows in front rather than towards divergence: behind costs twice as much
    blocks.add_slack_rows(eye, -eye, data.lo_px + behind, 2.0 * w_bound)  # lo - Δ >= -behind - s
    blocks.add_slack_rows(-eye, -eye, front - data.hi_px, w_bound)  # hi - Δ <= front + s
    for weight, operator, span in zip(settings.smooth_weights, differences, spans):
        if weight > 0 and operator.shape[0]:
            blocks.add_abs(operator, np.zeros(operator.shape[0]), weight * span)
    speed_px = settings.max_speed_pct_per_s * pct / data.fps  # px per video frame
    if math.isfinite(speed_px) and differences[0].shape[0]:
        limit = np.full(differences[0].shape[0], speed_px)
        blocks.add_hard(sparse.vstack([differences[0], -differences[0]]), np.r_[limit, limit])
    if settings.goal in ("fit", "behind"):
        target = np.zeros(n)
    else:
        target = data.target_px if settings.goal == "percentile" and data.target_px is not None else data.median_px
    blocks.add_abs(eye, target, w_goal * per_sample * _ease_in(data, settings.ease_in_frames))
    cuts = np.flatnonzero(data.shot[1:] != data.shot[:-1])
    if len(cuts) and math.isfinite(settings.max_cut_jump_pct):
        # median after the cut minus before: jump = offset + J Δ, held within ±limit (soft)
        a, b = cuts, cuts + 1
        rows = np.r_[np.arange(len(cuts)), np.arange(len(cuts))]
        jump = sparse.csr_matrix((np.r_[scale[a], -scale[b]], (rows, np.r_[a, b])), shape=(len(cuts), n))
        offset = data.median_px[b] * scale[b] - data.median_px[a] * scale[a]
        jump_limit = settings.max_cut_jump_pct * pct
        minus = -sparse.identity(len(cuts), format="csr")
        blocks.add_slack_rows(
            sparse.vstack([jump, -jump]),
            sparse.vstack([minus, minus]),
            np.r_[jump_limit - offset, jump_limit + offset],
            w_jump,
        )
    return blocks.solve()


class _Blocks:
    """Rows ``A_Δ Δ + A_s s <= b`` of an LP over Δ (free) and non-negative slacks s, built block by block."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.rows: list[tuple[sparse.csr_matrix, sparse.csr_matrix | None, np.ndarray]] = []
        self.costs: list[np.ndarray] = []

    def add_hard(self, a_delta: sparse.spmatrix, bound: npt.ArrayLike) -> None:
        self.rows.append((sparse.csr_matrix(a_delta), None, np.asarray(bound, dtype=np.float64)))

    def add_slack_rows(
        self, a_delta: sparse.spmatrix, a_slack: sparse.spmatrix, bound: npt.ArrayLike, weight: npt.ArrayLike
    ) -> None:
        """Rows with their own block of slacks (``a_slack``'s columns), each slack costing ``weight``."""
        a_slack = sparse.csr_matrix(a_slack)
        self.rows.append((sparse.csr_matrix(a_delta), a_slack, np.asarray(bound, dtype=np.float64)))
        self.costs.append(np.broadcast_to(np.asarray(weight, dtype=np.float64), (a_slack.shape[1],)).copy())

    def add_abs(self, operator: sparse.spmatrix, target: npt.ArrayLike, weight: npt.ArrayLike) -> None:
        """Cost ``weight * |operator Δ - target|``: one slack e per row with ``±(operator Δ - target) <= e``."""
        minus = -sparse.identity(operator.shape[0], format="csr")
        target = np.asarray(target, dtype=np.float64)
        self.add_slack_rows(
            sparse.vstack([operator, -operator]), sparse.vstack([minus, minus]), np.r_[target, -target], weight
        )

    def solve(self) -> np.ndarray:
        slack_count = sum(len(c) for c in self.costs)
        blocks, offset = [], 0
        for a_delta, a_slack, _ in self.rows:
            m = a_delta.shape[0]
            width = 0 if a_slack is None else a_slack.shape[1]
            parts = [a_delta, sparse.csr_matrix((m, offset))]
            if a_slack is not None:
                parts.append(a_slack)
            parts.append(sparse.csr_matrix((m, slack_count - offset - width)))
            blocks.append(sparse.hstack(parts))
            offset += width
        cost = np.r_[np.zeros(self.n), np.concatenate(self.costs) if self.costs else []]
        result = linprog(
            cost,
            A_ub=sparse.vstack(blocks, format="csc"),
            b_ub=np.concatenate([r[2] for r in self.rows]),
            bounds=[(None, None)] * self.n + [(0, None)] * slack_count,
            method="highs",
        )
        if result.status != 0:
            raise UserError(
                f"The ZDP optimiser found no trajectory ({result.message}); relax the recipe's speed limit."
            )
        return result.x[: self.n]


def _differences(frame: np.ndarray, shot: np.ndarray) -> tuple[list[sparse.csr_matrix], list[np.ndarray]]:
    """1st, 2nd and 3rd difference operators per frame of video time, each only within one shot,
    and for every row the frames it stands for (the shot's frames per analysed frame).

    On analysed frames ``gap`` apart, the k-th difference is the (k-1)-th's difference divided by
    the gap between their centres, so every order is in px/frame^k whatever the analysis rate.
    """
    n = len(frame)
    operators: list[list[sparse.csr_matrix]] = [[], [], []]
    spans: list[list[np.ndarray]] = [[], [], []]
    for s in np.unique(shot):
        index = np.flatnonzero(shot == s)
        times = frame[index].astype(np.float64)
        span = (times[-1] - times[0]) / (len(times) - 1) if len(times) > 1 else 1.0
        place = sparse.csr_matrix((np.ones(len(index)), (np.arange(len(index)), index)), shape=(len(index), n))
        current = sparse.identity(len(index), format="csr")
        for order in range(3):
            if current.shape[0] < 2:
                break
            current = sparse.diags(1.0 / np.diff(times)) @ (current[1:] - current[:-1])
            times = (times[:-1] + times[1:]) / 2.0
            operators[order].append(sparse.csr_matrix(current) @ place)
            spans[order].append(np.full(current.shape[0], span))
    return (
        [sparse.vstack(o, format="csr") if o else sparse.csr_matrix((0, n)) for o in operators],
        [np.concatenate(w) if w else np.zeros(0) for w in spans],
    )


def _frames_per_sample(data: TrajectoryInput) -> np.ndarray:
    """For every analysed frame, how many video frames it stands for: its shot's frames per analysed frame."""
    span = np.ones(len(data.frame))
    for s in np.unique(data.shot):
        inside = data.shot == s
        frames = data.frame[inside]
        if len(frames) > 1:
            span[inside] = (frames[-1] - frames[0]) / (len(frames) - 1)
    return span


def _ease_in(data: TrajectoryInput, ease_in_frames: int) -> np.ndarray:
    """Goal weight per analysed frame: ramps 0 -> 1 over the first ease_in_frames of every shot after the first."""
    weight = np.ones(len(data.frame))
    if ease_in_frames <= 0:
        return weight
    for shot in np.unique(data.shot)[1:]:
        inside = data.shot == shot
        since = data.frame[inside] - data.frame[inside].min()
        weight[inside] = np.clip((since + 1) / (ease_in_frames + 1), 0.0, 1.0)
    return weight


def _frame_shots(data: TrajectoryInput) -> np.ndarray:
    """Shot number of every video frame, from the shot starts (or each shot's first analysed frame)."""
    shots = np.unique(data.shot)
    if data.shot_start_frames is not None:
        starts = np.asarray(data.shot_start_frames, dtype=np.int64)
        numbers = np.arange(1, len(starts) + 1)
    else:
        starts = np.array([data.frame[data.shot == s].min() for s in shots])
        starts[0] = 0
        numbers = shots
    index = np.searchsorted(starts, np.arange(data.frame_count), side="right") - 1
    return numbers[np.clip(index, 0, len(numbers) - 1)]


def _interpolate(data: TrajectoryInput, shift: np.ndarray, frame_shot: np.ndarray) -> np.ndarray:
    """Δ for every frame: linear between analysed frames of the same shot, held at shot ends.

    A shot with no analysed frame takes Δ from the nearest analysed frames of the video.
    """
    frames = np.arange(data.frame_count)
    result = np.interp(frames, data.frame, shift)
    for shot in np.unique(frame_shot):
        inside = data.shot == shot
        if inside.any():
            mask = frame_shot == shot
            result[mask] = np.interp(frames[mask], data.frame[inside], shift[inside])
    return result
