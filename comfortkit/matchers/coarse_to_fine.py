"""Coarse-to-fine signed SGBM: find the scene's range at low resolution, match finely only there."""

from __future__ import annotations

import math

import cv2
import numpy as np

from comfortkit.disparity import Disparity, SearchRange, lands_in_right_view
from comfortkit.matchers.sgbm import signed_sgbm


class CoarseToFineMatcher:
    """Two passes of signed SGBM; cost follows the scene's depth span, not the search range.

    1. SGBM (block 5, uniqueness 15 %) at 1/``coarse_factor`` size over the whole given range
       (``factor³`` less work). Its p1..p99 is taken over pixels matched inside the view and away
       from the frame edges by more than the disparity (there a pixel may have no match at all,
       and its guess spreads the range: teddy's went from 32..102 px to -90..101 px without this).
    2. SGBM at full size over that range, widened by at least
       ``margin_px`` each side (px at full size; SGBM takes hypotheses by 16, the slack is split
       evenly), clipped to the given range.
    3. A 5x5 bilateral filter on the disparity (range σ ``smoothing_px``): it averages only
       values within a few px of each other, so depth edges stay, and it softens SGBM's
       sub-pixel "pixel-locking" (EPE −0.02 px on all four bench pairs, ≈ 3 ms).
    Because the fine range moves with the content, a ZDP shift changes neither the work nor
    the result (flat EPE over Δ), and any |Δ| inside the search range works.
    """

    def __init__(
        self,
        coarse_factor: int = 4,
        margin_px: float = 6.0,
        block_size: int = 3,
        colour: bool = False,
        coarse_percentile: float = 1.0,
        coarse_uniqueness_pct: int = 15,
        smoothing_px: float = 2.0,
    ):
        self.coarse_factor = coarse_factor
        self.coarse_percentile = coarse_percentile
        self.coarse_uniqueness_pct = coarse_uniqueness_pct
        self.margin_px = margin_px
        self.block_size = block_size
        self.colour = colour
        self.smoothing_px = smoothing_px

    def scene_range(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> SearchRange:
        """The range the scene occupies (px at full size), estimated from the coarse pass."""
        f = self.coarse_factor
        size = (max(16, left.shape[1] // f), max(16, left.shape[0] // f))
        small_left, small_right = (cv2.resize(view, size, interpolation=cv2.INTER_AREA) for view in (left, right))
        scale = left.shape[1] / size[0]
        coarse = signed_sgbm(
            small_left,
            small_right,
            search.min_px / scale,
            search.max_px / scale,
            block_size=5,
            uniqueness_pct=self.coarse_uniqueness_pct,
        )
        x = np.arange(size[0])[None, :]
        trusted = coarse.valid & lands_in_right_view(coarse.px)  # matched in the view, not the padding
        if trusted.mean() < 0.05:
            return search
        percentiles = [self.coarse_percentile, 100 - self.coarse_percentile]
        low, high = np.percentile(coarse.px[trusted], percentiles)
        # Columns within |d| of the frame edge may have no match at all; their guesses spread the range.
        inner = trusted & (x >= max(0.0, high)) & (x <= size[0] - 1 + min(0.0, low))
        if inner.mean() >= 0.05:
            low, high = np.percentile(coarse.px[inner], percentiles)
        low, high = low * scale, high * scale
        count = 16 * math.ceil((high - low + 2 * self.margin_px) / 16)
        start = math.floor((low + high - count) / 2)
        start = max(search.min_px, min(start, math.floor(search.max_px) - count + 1))  # slide inside the range
        end = min(search.max_px, start + count - 1)
        return SearchRange(start, end) if start < end else search

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity:
        scene = self.scene_range(left, right, search)
        fine = signed_sgbm(left, right, scene.min_px, scene.max_px, self.block_size, self.colour)
        if self.smoothing_px <= 0:
            return fine
        return Disparity(px=cv2.bilateralFilter(fine.px, 5, self.smoothing_px, 2.0), valid=fine.valid)
