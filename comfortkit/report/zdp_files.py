"""What a reposition plan does, as files: zdp.csv per frame, report/zdp_shots.csv per shot, report/zdp_depth_script.png.

Disparities in %W of the per-eye width, shifts in px at that width and %W; ``d_new = s (d_old - Δ)``
with ``s = N / (N - crop)`` (1 with black edges). A shot's budget status is ``inside`` (every analysed
frame within the limits, 0.001 %W tolerance), ``outside`` or ``infeasible`` (some frame's range is
wider than the budget: no shift can fit it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from comfortkit.comfort import BudgetLimits
from comfortkit.report.agg import plt
from comfortkit.report.depth_script import draw_depth_band
from comfortkit.report.figures import BEHIND_COLOUR, FRONT_COLOUR
from comfortkit.report.tables import csv_text
from comfortkit.repositioning.corrections import COLUMNS as CORRECTION_COLUMNS
from comfortkit.repositioning.corrections import correction_row
from comfortkit.repositioning.zdp import Trajectory
from comfortkit.runtime.writing import atomic_path, write_text_atomic

ZDP_COLUMNS = [
    "frame",
    "time_s",
    "shot",
    "zdp_shift_px",
    "zdp_shift_pct",
    "disp_p1_pct_before",
    "disp_p99_pct_before",
    "disp_p1_pct_after",
    "disp_p99_pct_after",
    "feasible",
]
SHOT_COLUMNS = [
    "shot",
    "start_frame",
    "end_frame",
    "shift_min_px",
    "shift_max_px",
    "shift_min_pct",
    "shift_max_pct",
    "max_speed_pct_per_s",
    "crop_px",
    "cut_jump_before_pct",
    "cut_jump_after_pct",
    "disp_p1_pct_before",
    "disp_p99_pct_before",
    "disp_p1_pct_after",
    "disp_p99_pct_after",
    "excess_max_pct",
    "status_before",
    "status_after",
]
INSIDE_TOLERANCE_PCT = 1e-3


def outside_pct(lo_pct: np.ndarray, hi_pct: np.ndarray, limits: BudgetLimits) -> np.ndarray:
    """How far (%W) each frame's p1..p99 range reaches past the front and behind limits (0 = inside)."""
    return np.maximum(0.0, hi_pct - limits.front_max_pct) + np.maximum(0.0, -limits.behind_max_pct - lo_pct)


def zdp_csv(plan: Trajectory, frame_times_s: np.ndarray) -> str:
    """One row per video frame, timed by its timestamp (empty for a lost frame); the before/after
    percentiles and ``feasible`` only on analysed frames."""
    pct = 100.0 / plan.eye_width_px
    analysed = {int(f): i for i, f in enumerate(plan.sample_frame)}
    rows = []
    for frame, shot in enumerate(plan.shot):
        i = analysed.get(frame)
        measured = (
            ["", "", "", "", ""]
            if i is None
            else [
                plan.lo_before_px[i] * pct,
                plan.hi_before_px[i] * pct,
                plan.lo_after_px[i] * pct,
                plan.hi_after_px[i] * pct,
                int(plan.feasible[i]),
            ]
        )
        rows.append(
            [frame, frame_times_s[frame], int(shot), plan.shift_px[frame], plan.shift_px[frame] * pct, *measured]
        )
    return csv_text(ZDP_COLUMNS, rows)


def shot_rows(plan: Trajectory, limits: BudgetLimits) -> list[dict]:
    """Per shot: shift range, fastest change, crop, cut jumps and budget status before and after."""
    pct = 100.0 / plan.eye_width_px
    rows, previous = [], None
    for shot in np.unique(plan.shot):
        frames = np.flatnonzero(plan.shot == shot)
        shift = plan.shift_px[frames]
        inside = plan.sample_shot == shot
        speed = np.abs(np.diff(shift)).max() * pct * plan.fps if len(shift) > 1 else 0.0
        row = {
            "shot": int(shot),
            "start_frame": int(frames[0]),
            "end_frame": int(frames[-1]),
            "shift_min_px": shift.min(),
            "shift_max_px": shift.max(),
            "shift_min_pct": shift.min() * pct,
            "shift_max_pct": shift.max() * pct,
            "max_speed_pct_per_s": speed,
            "crop_px": float(plan.crop_px[frames[0]]),
        }
        if inside.any():
            lo_b, hi_b = plan.lo_before_px[inside] * pct, plan.hi_before_px[inside] * pct
            lo_a, hi_a = plan.lo_after_px[inside] * pct, plan.hi_after_px[inside] * pct
            first, last = np.flatnonzero(inside)[[0, -1]]
            row |= {
                "disp_p1_pct_before": lo_b.min(),
                "disp_p99_pct_before": hi_b.max(),
                "disp_p1_pct_after": lo_a.min(),
                "disp_p99_pct_after": hi_a.max(),
                "excess_max_pct": plan.excess_px[inside].max() * pct,
                "status_before": _status(lo_b, hi_b, plan.feasible[inside], limits),
                "status_after": _status(lo_a, hi_a, plan.feasible[inside], limits),
            }
            if previous is not None:
                row["cut_jump_before_pct"] = (plan.median_before_px[first] - plan.median_before_px[previous]) * pct
                row["cut_jump_after_pct"] = (plan.median_after_px[first] - plan.median_after_px[previous]) * pct
            previous = last
        rows.append({column: row.get(column, float("nan")) for column in SHOT_COLUMNS})
    return rows


def _status(lo_pct: np.ndarray, hi_pct: np.ndarray, feasible: np.ndarray, limits: BudgetLimits) -> str:
    if (outside_pct(lo_pct, hi_pct, limits) <= INSIDE_TOLERANCE_PCT).all():
        return "inside"
    return "outside" if feasible.all() else "infeasible"


def depth_script_before_after(plan: Trajectory, limits: BudgetLimits, title: str, path: Path) -> Path:
    """Before and after p1-p99 bands (red in front, blue behind) and the shift Δ in %W, on one time axis."""
    pct = 100.0 / plan.eye_width_px
    t = plan.sample_frame / plan.fps
    cuts_s = (np.flatnonzero(np.diff(plan.shot)) + 1) / plan.fps
    figure, axes = plt.subplots(
        3, 1, figsize=(12, 8), sharex=True, layout="constrained", gridspec_kw={"height_ratios": [3, 3, 2]}
    )
    for ax, lo, hi, median, label in (
        (axes[0], plan.lo_before_px, plan.hi_before_px, plan.median_before_px, "before"),
        (axes[1], plan.lo_after_px, plan.hi_after_px, plan.median_after_px, "after"),
    ):
        lo, hi, median = lo * pct, hi * pct, median * pct
        draw_depth_band(ax, t, lo, median, hi, cuts_s, len(plan.shift_px) / plan.fps)
        ax.axhline(0.0, color="black", linewidth=0.8)
        ax.axhline(
            limits.front_max_pct,
            color=FRONT_COLOUR,
            linestyle="--",
            linewidth=1,
            label=f"front {limits.front_max_pct:.2f} %W",
        )
        ax.axhline(
            -limits.behind_max_pct,
            color=BEHIND_COLOUR,
            linestyle="--",
            linewidth=1,
            label=f"behind {limits.behind_max_pct:.2f} %W",
        )
        bad = ~plan.feasible
        if bad.any():
            ax.plot(t[bad], hi[bad], "x", color="purple", markersize=4, label="infeasible frame")
        ax.set_ylabel(f"{label}: disparity (%W)")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower left", fontsize=7, ncol=6)
    frames = np.arange(len(plan.shift_px))
    axes[2].plot(
        frames / plan.fps,
        plan.shift_px * pct,
        color="darkgreen",
        linewidth=1.2,
        drawstyle="steps-post",
        label="ZDP shift Δ (+ = pushed behind)",
    )
    axes[2].axhline(0.0, color="black", linewidth=0.8)
    axes[2].set_ylabel("Δ (%W)")
    axes[2].legend(loc="lower left", fontsize=7)
    axes[2].grid(alpha=0.3)
    for cut in np.flatnonzero(np.diff(plan.shot)) + 1:
        for ax in axes:
            ax.axvline(cut / plan.fps, color="gray", linewidth=0.8)
    axes[2].set_xlim(0, len(plan.shift_px) / plan.fps)
    axes[2].set_xlabel("time (s)")
    axes[0].set_title(title)
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=110, format="png")
    plt.close(figure)
    return path


def write_zdp_outputs(
    plan: Trajectory,
    limits: BudgetLimits,
    title: str,
    out_dir: Path,
    frame_times_s: np.ndarray,
    corrections: list | None = None,
) -> list[Path]:
    """zdp.csv in ``out_dir``, the per-shot table and the before/after picture in ``out_dir/report``.

    ``corrections`` (one ShotCorrection per shot, when the recipe has any) add
    their columns to the per-shot table.
    """
    report = out_dir / "report"
    written = [out_dir / "zdp.csv", report / "zdp_shots.csv", report / "zdp_depth_script.png"]
    write_text_atomic(written[0], zdp_csv(plan, frame_times_s))
    rows = shot_rows(plan, limits)
    if corrections:
        by_shot = {c.shot: correction_row(c) for c in corrections}
        rows = [r | by_shot[r["shot"]] for r in rows]
    write_text_atomic(
        written[1],
        csv_text(SHOT_COLUMNS + (list(CORRECTION_COLUMNS) if corrections else []), [list(r.values()) for r in rows]),
    )
    depth_script_before_after(plan, limits, title, written[2])
    return written
