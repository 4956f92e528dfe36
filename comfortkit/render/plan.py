"""From an analysis and a recipe to a render plan: the ZDP trajectory and every frame's shift, crop and windows."""

from __future__ import annotations

import numpy as np

from comfortkit.pipeline import Analysis
from comfortkit.recipe import Recipe
from comfortkit.render.hit import floating_window_px
from comfortkit.render.rerender import FramePlan
from comfortkit.zdp import Trajectory, TrajectoryInput, plan_trajectory


def trajectory_input(analysis: Analysis, recipe: Recipe, swapped: frozenset[int] = frozenset()) -> tuple[TrajectoryInput, np.ndarray]:
    """The analysed frames with statistics (frames with too few valid pixels are left out) in px at N.

    ``swapped``: shots whose eyes the render swaps back (comfortkit.corrections): their disparity
    is negated (p1 <-> -p99). Returns the input and the mask of the analysis rows it kept.
    """
    table = analysis.frames
    n = analysis.source.eye_width_px
    keep = np.isfinite(table.disp_p1_pct) & np.isfinite(table.disp_p99_pct) & np.isfinite(table.disp_p50_pct)
    flip = np.isin(table.shot, list(swapped))

    def px(percentile: int) -> np.ndarray:
        column = lambda p: np.asarray(getattr(table, f"disp_p{p}_pct"), dtype=np.float64)  # noqa: E731
        return np.where(flip, -column(100 - percentile), column(percentile))[keep] * n / 100.0

    target = px(recipe["placement.percentile"])
    data = TrajectoryInput(frame=table.frame[keep], shot=table.shot[keep], lo_px=px(1),
                           hi_px=px(99), median_px=px(50),
                           frame_count=analysis.frame_count, fps=analysis.source.info.fps, eye_width_px=n,
                           target_px=target, shot_start_frames=np.array([s.start_frame for s in analysis.shots]))
    return data, keep


def render_plan(analysis: Analysis, recipe: Recipe, swapped: frozenset[int] = frozenset()) -> tuple[Trajectory, FramePlan, np.ndarray]:
    """The trajectory, the per-frame plan (with floating windows if the recipe asks) and the kept-rows mask."""
    data, keep = trajectory_input(analysis, recipe, swapped)
    trajectory = plan_trajectory(data, recipe.trajectory_settings())
    windows = np.zeros((2, analysis.frame_count))
    if recipe["render.floating_window"]:
        for side, share in enumerate((analysis.frames.window_left_share, analysis.frames.window_right_share)):
            widths = floating_window_px(trajectory.sample_shot, trajectory.hi_after_px, np.asarray(share)[keep])
            windows[side] = [widths.get(int(s), 0.0) for s in trajectory.shot]
    return trajectory, FramePlan(trajectory.shift_px, trajectory.crop_px, windows[0], windows[1]), keep
