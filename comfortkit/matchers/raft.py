"""RAFT-Stereo as a signed matcher (comfortkit.neural, torch optional), and the re-position baseline.

Importing this module needs no torch; building a matcher does. Weights are a file the user
provides (an original ``raftstereo-*.pth`` or a `comfort train` checkpoint): nothing is
downloaded, ever.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from comfortkit.constants import REPOSITION_PCT
from comfortkit.disparity import Disparity, SearchRange, lands_in_right_view, right_view_x
from comfortkit.errors import UserError
from comfortkit.io.pairs import shift_image_x


class RaftMatcher:
    """Iterative RAFT-Stereo on the given pair; px at the pair's width.

    Validity: a forward-backward check. The right view's disparity is the network's output
    on the mirrored, swapped pair (mirroring keeps ``d = x_L - x_R``); a left pixel is valid
    when its match lands inside the right view, the two estimates agree within
    ``lr_tolerance_px``, and ``d`` lies in the search range.
    """

    def __init__(
        self, weights: str | None = None, iterations: int = 12, device: str | None = None, lr_tolerance_px: float = 1.0
    ):
        if not weights:
            raise UserError(
                "The raft matcher needs weights: pass a RAFT-Stereo .pth or a `comfort train` checkpoint "
                "(--weights PATH)."
            )
        from comfortkit.neural import require_torch

        require_torch()
        from comfortkit.neural.checkpoint import load_model
        from comfortkit.neural.device import resolve_device

        self.model, _ = load_model(weights, resolve_device(device))
        self.iterations = iterations
        self.lr_tolerance_px = lr_tolerance_px

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity:
        from comfortkit.neural.inference import predict_disparity

        forward = predict_disparity(self.model, left, right, self.iterations)
        backward = predict_disparity(self.model, right[:, ::-1], left[:, ::-1], self.iterations)[:, ::-1]
        return Disparity(
            px=forward, valid=_consistent(forward, backward, self.lr_tolerance_px) & _inside(forward, search)
        )


class RaftRepositionMatcher:
    """The practitioner's baseline for one-sided checkpoints (seed paper, supplementary "re-position").

    The right view moves left by ``budget_pct`` of the width (``d' = d + B``), so content up to
    B px behind the screen reaches the positive range the checkpoint knows; ``d = d' - B``.
    Default 2.9 %W: 1° at three screen heights on 16:9 (3DC guideline, seed paper).
    """

    def __init__(self, budget_pct: float = REPOSITION_PCT, **raft_options: Any):
        self.raft = RaftMatcher(**raft_options)
        self.budget_pct = budget_pct

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity:
        budget_px = round(self.budget_pct / 100 * left.shape[1])
        moved = self.raft.match(
            left, shift_image_x(right, -budget_px), SearchRange(search.min_px + budget_px, search.max_px + budget_px)
        )
        return Disparity(px=moved.px - np.float32(budget_px), valid=moved.valid)


def _consistent(forward: np.ndarray, backward: np.ndarray, tolerance_px: float) -> np.ndarray:
    """Left pixels whose match ``x - d`` is inside the right view and whose right-view disparity agrees."""
    width = forward.shape[1]
    columns = np.clip(np.rint(right_view_x(forward)), 0, width - 1).astype(np.intp)
    seen = np.take_along_axis(backward, columns, axis=1)
    return lands_in_right_view(forward) & (np.abs(forward - seen) <= tolerance_px)


def _inside(disparity: np.ndarray, search: SearchRange) -> np.ndarray:
    return (disparity >= search.min_px) & (disparity <= search.max_px)
