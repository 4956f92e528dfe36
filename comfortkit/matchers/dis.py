"""DIS optical flow (Kroeger et al., ECCV 2016; OpenCV) read as signed disparity."""

from __future__ import annotations

import cv2
import numpy as np

from comfortkit.disparity import Disparity, SearchRange

PRESETS = {
    "ultrafast": cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST,
    "fast": cv2.DISOPTICAL_FLOW_PRESET_FAST,
    "medium": cv2.DISOPTICAL_FLOW_PRESET_MEDIUM,
}


class DisMatcher:
    """Flow left → right gives ``x_R = x_L + u``, so ``d = -u``; no hypothesis range, any sign.

    Valid where the backward flow (right → left) sampled at ``x_L + u`` returns within
    ``consistency_px`` (forward-backward check), the vertical flow is below ``consistency_px``
    (a rectified pair has none), and ``d`` lies in the given search range (the only use of it).
    ``px`` keeps the flow everywhere (clipped to the range): DIS is dense, and its unchecked
    values are closer than a background fill (motorcycle, 960 px: EPE 1.73 vs 1.91 px).
    """

    def __init__(self, preset: str = "medium", consistency_px: float = 1.0):
        self.preset = preset
        self.consistency_px = consistency_px

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity:
        flow = cv2.DISOpticalFlow.create(PRESETS[self.preset])
        gray_left, gray_right = (cv2.cvtColor(view, cv2.COLOR_RGB2GRAY) for view in (left, right))
        # OpenCV takes None for the initial flow (none: computed from scratch); its stubs require an array
        forward = flow.calc(gray_left, gray_right, None)  # type: ignore[call-overload]
        backward = flow.calc(gray_right, gray_left, None)  # type: ignore[call-overload]
        height, width = gray_left.shape
        map_x = np.arange(width, dtype=np.float32)[None, :] + forward[..., 0]
        map_y = np.arange(height, dtype=np.float32)[:, None] + forward[..., 1]
        returned = cv2.remap(backward, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=1e6)
        px = -forward[..., 0]
        valid = np.hypot(*(forward + returned).transpose(2, 0, 1)) <= self.consistency_px
        valid &= (np.abs(forward[..., 1]) <= self.consistency_px) & (px >= search.min_px) & (px <= search.max_px)
        return Disparity(px=np.clip(px, search.min_px, search.max_px), valid=valid)
