"""Two one-sided references for `comfort bench`: what released matchers do, and the usual workaround.

Neither honours the negative part of the search range on purpose: they show the regime the
seed paper measures (docs/science.md §4), and are not meant for analysis.
"""

from __future__ import annotations

import numpy as np

from comfortkit.constants import REPOSITION_PCT
from comfortkit.disparity import Disparity, SearchRange
from comfortkit.io.pairs import shift_image_x
from comfortkit.matchers.sgbm import signed_sgbm


class OneSidedMatcher:
    """Signed SGBM restricted to ``[0, search.max_px]``: content behind the screen cannot be expressed."""

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity:
        return signed_sgbm(left, right, 0.0, max(1.0, search.max_px))


class RepositionMatcher:
    """Moves the right view left by ``r = round(2.9 %W)`` px (``d + r``), matches one-sided, subtracts ``r``.

    Correct while the scene stays in front of ``-r``; beyond it fails like ``onesided``.
    """

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity:
        shift_px = round(REPOSITION_PCT / 100.0 * left.shape[1])
        moved = signed_sgbm(left, shift_image_x(right, -shift_px), 0.0, max(1.0, search.max_px))
        return Disparity(px=moved.px - np.float32(shift_px), valid=moved.valid)
