"""The seed paper's signed supervision: random crops of pairs whose ZDP is moved by Δ, relabelled ``d' = d - Δ``.

Δ is drawn uniformly from a set given in px at 960 px width (paper: {-16, 0, +16, +24, +32},
SceneFlow at 960 px) and scaled to each pair's width, rounded to whole px so the shifted
view is an exact copy (no resampling blur that would give Δ ≠ 0 away). A fixed fraction
of every batch stays unshifted (paper: half) to keep positive-disparity competence.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from comfortkit.constants import PAPER_DELTAS_PX, delta_at_width_px
from comfortkit.disparity import lands_in_right_view
from comfortkit.errors import UserError
from comfortkit.io.pairs import StereoPair, shift_zdp

MAX_SUPERVISED_PX = 700.0
"""RAFT-Stereo's training ignores |d| above this (``train_stereo.py``, ``max_flow``)."""


def supervised(disparity_px: np.ndarray) -> np.ndarray:
    """Pixels with known ground truth whose match ``x - d`` lies inside the right view (bool HxW)."""
    with np.errstate(invalid="ignore"):
        return lands_in_right_view(disparity_px) & (np.abs(disparity_px) < MAX_SUPERVISED_PX)


@dataclass(frozen=True)
class Batch:
    """Uint8 views (B,H,W,3), ground truth (B,H,W) px (NaN unknown), supervision mask, and each sample's Δ px."""

    left: np.ndarray
    right: np.ndarray
    disparity_px: np.ndarray
    valid: np.ndarray
    delta_px: np.ndarray


class SignedCropSampler:
    """Batches of random ``crop_hw_px`` crops from ``pairs`` (a sequence of StereoPair, read on access)."""

    def __init__(
        self,
        pairs: Sequence[StereoPair],
        crop_hw_px: tuple[int, int],
        deltas_px_at_960: Sequence[float] = PAPER_DELTAS_PX,
        unshifted_fraction: float = 0.5,
    ):
        if len(pairs) == 0:
            raise UserError("No training pairs with ground truth were found.")
        if not 0 <= unshifted_fraction <= 1:
            raise UserError(f"The unshifted fraction must lie in [0, 1], not {unshifted_fraction}.")
        self.pairs = pairs
        self.crop_hw_px = tuple(crop_hw_px)
        self.deltas_px_at_960 = tuple(float(d) for d in deltas_px_at_960)
        self.unshifted_fraction = unshifted_fraction

    def batch(self, batch_size: int, rng: np.random.Generator) -> Batch:
        """The first ``round(unshifted_fraction · B)`` samples keep Δ = 0; the rest draw Δ from the set."""
        n_unshifted = int(round(self.unshifted_fraction * batch_size))
        samples = [self.sample(rng, shifted=i >= n_unshifted) for i in range(batch_size)]
        return Batch(*(np.stack(column) for column in zip(*samples)))

    def sample(
        self, rng: np.random.Generator, shifted: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
        pair = self.pairs[int(rng.integers(len(self.pairs)))]
        delta_px = delta_at_width_px(rng.choice(self.deltas_px_at_960), pair.width_px) if shifted else 0
        moved = shift_zdp(pair, delta_px) if delta_px else pair
        height, width = self.crop_hw_px
        if pair.left.shape[0] < height or pair.left.shape[1] < width:
            raise UserError(
                f"Pair '{pair.name}' ({pair.left.shape[1]}x{pair.left.shape[0]}) is smaller than "
                f"the {width}x{height} crop."
            )
        y = int(rng.integers(pair.left.shape[0] - height + 1))
        x = int(rng.integers(pair.left.shape[1] - width + 1))
        window = np.s_[y : y + height, x : x + width]
        if moved.disparity_px is None:  # find_pairs gives pairs with ground truth; another caller may not
            raise UserError(f"Pair '{pair.name}' has no ground-truth disparity to train on.")
        return (
            moved.left[window],
            moved.right[window],
            moved.disparity_px[window],
            supervised(moved.disparity_px)[window],
            delta_px,
        )
