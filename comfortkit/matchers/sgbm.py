"""OpenCV semi-global matching over a signed range, edge-padded (docs/science.md §4)."""

from __future__ import annotations

import math

import cv2
import numpy as np

from comfortkit.disparity import Disparity, SearchRange
from comfortkit.matchers.fill import fill_from_background


def signed_sgbm(
    left: np.ndarray,
    right: np.ndarray,
    min_px: float,
    max_px: float,
    block_size: int = 3,
    colour: bool = False,
    uniqueness_pct: int = 5,
) -> Disparity:
    """StereoSGBM (3-way) over the signed hypotheses ``[min_px, max_px]`` (px, rounded outwards).

    SGBM leaves columns ``x < minD + numD`` and ``x >= W + minD`` unmatched; padding both edges
    by those widths (replicate) before matching and cropping after removes that loss.
    Penalties P1 = 8·C·b², P2 = 32·C·b² (C channels, b block size: OpenCV's sample values).
    Validity: SGBM's uniqueness test and the range itself (numD is rounded up to 16). Invalid
    pixels are filled from the background (the farther of the nearest valid values on their
    row, as KITTI's devkit does), so ``px`` is dense.
    Defaults chosen with `comfort bench` at 960 px (grey, b = 3, uniqueness 5 %): colour is 0.05 px
    better on motorcycle but 1.0 px worse on venus and 0.4 px on teddy; b = 5 and P2 = 48·b²
    trade motorcycle for tsukuba/teddy.
    """
    min_d = math.floor(min_px)
    num_d = max(16, int(math.ceil((math.ceil(max_px) - min_d + 1) / 16.0)) * 16)
    pad_left, pad_right = max(0, min_d + num_d), max(0, -min_d)
    channels = 3 if colour else 1
    views = [view if colour else cv2.cvtColor(view, cv2.COLOR_RGB2GRAY) for view in (left, right)]
    padded = [cv2.copyMakeBorder(view, 0, 0, pad_left, pad_right, cv2.BORDER_REPLICATE) for view in views]
    b = block_size
    sgbm = cv2.StereoSGBM.create(
        minDisparity=min_d,
        numDisparities=num_d,
        blockSize=b,
        P1=8 * channels * b * b,
        P2=32 * channels * b * b,
        disp12MaxDiff=1,
        uniquenessRatio=uniqueness_pct,
        speckleWindowSize=0,
        mode=cv2.STEREO_SGBM_MODE_SGBM_3WAY,
    )
    raw = sgbm.compute(*padded)[:, pad_left : pad_left + left.shape[1]]
    px = raw.astype(np.float32) / 16.0
    valid = (raw >= min_d * 16) & (px >= min_px) & (px <= max_px)
    return Disparity(px=fill_from_background(np.clip(px, min_px, max_px), valid), valid=valid)


class SgbmMatcher:
    """Signed SGBM over the full search range: exact inside it, cost grows with its width."""

    def __init__(self, block_size: int = 3, colour: bool = False):
        self.block_size = block_size
        self.colour = colour

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity:
        return signed_sgbm(left, right, search.min_px, search.max_px, self.block_size, self.colour)
