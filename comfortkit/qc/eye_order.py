"""Are the eyes in order? Evidence from the half-occlusions at depth edges, not from the depth sign.

A background strip next to a foreground object is seen by one eye only. With the eyes in order,
the left view's strip lies just left of the object (the right eye, further right, sees the object
cover it): along a row the valid disparity steps *up* across an unmatched run about as wide as
the step, and the run belongs to the *left* (farther) surface, so the picture is continuous at
the run's left end and breaks at its right end, at the occluder's outline. With the eyes swapped
the first view is the right eye: the measured disparity is negated, the occluder is now the
surface with the *lower* measured disparity and sits on the run's left; the same up-step appears
(foreground → strip → background), but the outline is at the run's left end. A ZDP shift changes
neither, so the cue holds whatever the scene's depth sign.

Per analysed frame we count runs (invalid pixels of the matcher, 2..MAX_RUN_PX wide, at an up-step
of > MIN_STEP_PX that matches the run's width) whose picture breaks more at the right end
(``order_votes_in``) or at the left end (``order_votes_swapped``), by more than MIN_EDGE_LEVELS.
"""

from __future__ import annotations

import cv2
import numpy as np

from comfortkit.disparity import Disparity

MAX_RUN_PX = 64
MIN_STEP_PX = 1.5
MIN_EDGE_LEVELS = 4.0
"""The outline must be this much stronger (8-bit levels) at one end of the run than at the other."""
EDGE_WINDOW_PX = 3
"""The outline is looked for this far either side of each end of a run (the matcher's run ends are not exact)."""
SIDE_PX = 3
"""Valid pixels needed on each side of a run; the disparity of each side is their median."""
MIN_VOTES = 30
"""Fewer votes than this over a shot and the eye order is not measured."""
MIN_CONFIDENCE = 0.2
"""Below this the order is called ambiguous, not decided (clean shipped-pair clips score 0.5..0.9)."""


def order_votes(left_rgb: np.ndarray, disparity: Disparity) -> tuple[int, int]:
    """(votes for eyes in order, votes for swapped eyes) of one analysed frame."""
    valid = disparity.valid
    height, width = valid.shape
    padded = np.zeros((height, width + 2), np.int8)
    padded[:, 1:-1] = ~valid
    # Row-major, each row's changes alternate: a run's start (invalid begins), then its end; run = [start, end)
    rows, columns = np.nonzero(np.diff(padded, axis=1))
    rows, starts, ends = rows[0::2], columns[0::2], columns[1::2]
    run = ends - starts
    keep = (run >= 2) & (run <= MAX_RUN_PX) & (starts >= SIDE_PX + 1) & (ends <= width - SIDE_PX - 1)
    rows, starts, ends, run = rows[keep], starts[keep], ends[keep], run[keep]
    if len(rows) == 0:
        return 0, 0
    side = np.arange(SIDE_PX)
    left_cols, right_cols = starts[:, None] - 1 - side, ends[:, None] + side
    sides_valid = valid[rows[:, None], left_cols].all(axis=1) & valid[rows[:, None], right_cols].all(axis=1)
    step = np.median(disparity.px[rows[:, None], right_cols], axis=1) - np.median(
        disparity.px[rows[:, None], left_cols], axis=1
    )
    half_occlusion = sides_valid & (step > MIN_STEP_PX) & (np.abs(run - step) <= np.maximum(2.0, 0.5 * step))
    rows, starts, ends = rows[half_occlusion], starts[half_occlusion], ends[half_occlusion]
    smooth = cv2.GaussianBlur(left_rgb, (3, 3), 0).astype(np.int16)
    window = np.arange(-EDGE_WINDOW_PX, EDGE_WINDOW_PX)

    def outline(columns: np.ndarray) -> np.ndarray:
        """Strongest horizontal colour step (levels, any channel) in the window around ``columns``."""
        at = np.clip(columns[:, None] + window, 0, width - 2)
        return np.abs(smooth[rows[:, None], at + 1] - smooth[rows[:, None], at]).max(axis=(1, 2))

    break_left, break_right = outline(starts), outline(ends)
    contrast = break_right - break_left
    return int((contrast > MIN_EDGE_LEVELS).sum()), int((contrast < -MIN_EDGE_LEVELS).sum())


def eye_order(votes_in: int, votes_swapped: int) -> tuple[bool | None, float, str]:
    """(eyes_swapped, eyes_swapped_confidence 0..1, reason if not measured) from a shot's votes.

    Confidence is |2 s - 1| with s the share of the winning side: 0 = a coin toss, 1 = unanimous.
    """
    total = votes_in + votes_swapped
    if total < MIN_VOTES:
        return None, float("nan"), f"too few half-occlusions at depth edges ({total} < {MIN_VOTES})"
    share_swapped = votes_swapped / total
    confidence = abs(2 * share_swapped - 1)
    if confidence < MIN_CONFIDENCE:
        return (
            None,
            confidence,
            f"eye order ambiguous ({votes_in} half-occlusions say in order, {votes_swapped} swapped)",
        )
    return share_swapped > 0.5, confidence, ""
