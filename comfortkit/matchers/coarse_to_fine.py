"""Coarse-to-fine signed SGBM: find the scene's range at low resolution, match finely only there."""

from __future__ import annotations

import math

import cv2
import numpy as np

from comfortkit.disparity import Disparity, SearchRange
from comfortkit.matchers.registry import register
from comfortkit.matchers.sgbm import signed_sgbm


@register("c2f", "Coarse-to-fine signed SGBM: whole range at 1/4 size, then full size over the scene's own range")
class CoarseToFineMatcher:
    """Two passes of signed SGBM; cost follows the scene's depth span, not the search range.

    1. Grey SGBM at 1/``coarse_factor`` size over the whole given range (``factor²`` fewer pixels,
       ``factor`` fewer hypotheses).
    2. SGBM at full size over the coarse p1..p99 of valid pixels, widened by at least
       ``margin_px`` each side (px at full size; SGBM takes hypotheses by 16, the slack is split
       evenly), clipped to the given range.
    Because the fine range moves with the content, a ZDP shift changes neither the work nor
    the result (flat EPE over Δ), and any |Δ| inside the search range works.
    """

    def __init__(self, coarse_factor: int = 4, margin_px: float = 4.0, block_size: int = 3, colour: bool = False):
        self.coarse_factor = coarse_factor
        self.margin_px = margin_px
        self.block_size = block_size
        self.colour = colour

    def scene_range(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> SearchRange:
        """The range the scene occupies (px at full size), estimated from the coarse pass."""
        f = self.coarse_factor
        size = (max(16, left.shape[1] // f), max(16, left.shape[0] // f))
        small = [cv2.resize(view, size, interpolation=cv2.INTER_AREA) for view in (left, right)]
        scale = left.shape[1] / size[0]
        coarse = signed_sgbm(*small, search.min_px / scale, search.max_px / scale, colour=False)
        if coarse.valid.mean() < 0.05:
            return search
        p1, p99 = np.percentile(coarse.px[coarse.valid], [1, 99]) * scale
        count = 16 * math.ceil((p99 - p1 + 2 * self.margin_px) / 16)
        low = max(search.min_px, math.floor((p1 + p99 - count) / 2))
        high = min(search.max_px, low + count - 1)
        return SearchRange(low, high) if low < high else search

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity:
        scene = self.scene_range(left, right, search)
        return signed_sgbm(left, right, scene.min_px, scene.max_px, self.block_size, self.colour)
