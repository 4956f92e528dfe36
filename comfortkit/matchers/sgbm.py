"""OpenCV semi-global matching over a signed range, edge-padded (STEREO.md §4)."""

from __future__ import annotations

import math

import cv2
import numpy as np

from comfortkit.disparity import Disparity, SearchRange
from comfortkit.matchers.registry import register


@register("sgbm", "OpenCV StereoSGBM (3-way) over the signed range, edges padded so no column is lost")
class SgbmMatcher:
    """StereoSGBM with ``minDisparity < 0``.

    SGBM leaves columns ``x < minD + numD`` and ``x >= W + minD`` unmatched; padding both edges
    by those widths (replicate) before matching and cropping after removes that loss.
    Validity: SGBM's own left-right check (``disp12MaxDiff``) and uniqueness test.
    """

    def __init__(self, block_size: int = 5, mode: int = cv2.STEREO_SGBM_MODE_SGBM_3WAY, lr_tolerance_px: int = 1):
        self.block_size = block_size
        self.mode = mode
        self.lr_tolerance_px = lr_tolerance_px

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity:
        min_d = math.floor(search.min_px)
        num_d = max(16, int(math.ceil((math.ceil(search.max_px) - min_d + 1) / 16.0)) * 16)
        pad_left = max(0, min_d + num_d)
        pad_right = max(0, -min_d)
        gl = _padded_gray(left, pad_left, pad_right)
        gr = _padded_gray(right, pad_left, pad_right)
        b = self.block_size
        sgbm = cv2.StereoSGBM.create(
            minDisparity=min_d,
            numDisparities=num_d,
            blockSize=b,
            P1=8 * b * b,
            P2=32 * b * b,
            disp12MaxDiff=self.lr_tolerance_px,
            uniquenessRatio=5,
            speckleWindowSize=0,
            mode=self.mode,
        )
        raw = sgbm.compute(gl, gr)[:, pad_left : pad_left + left.shape[1]]
        valid = raw >= (min_d * 16)
        return Disparity(px=raw.astype(np.float32) / 16.0, valid=valid)


def _padded_gray(rgb: np.ndarray, pad_left: int, pad_right: int) -> np.ndarray:
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    return cv2.copyMakeBorder(gray, 0, 0, pad_left, pad_right, cv2.BORDER_REPLICATE)
