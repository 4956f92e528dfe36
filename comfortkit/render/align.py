"""Vertical alignment of the right eye: the affine warp that undoes a measured offset, roll and zoom, folded into the
HIT.

Display coordinates are px at the per-eye unsqueezed N x H, pixel i spanning [i, i + 1), centre
c = (N/2, H/2). qc/geometry.py's model says the right eye shows the aligned view's point Q at
``S = m R (Q - c) + c + (0, v)`` with m = 1 + scale_pct/100, R = [[cos r, sin r], [-sin r, cos r]]
(r = roll, counter-clockwise as displayed, y down) and v = vertical_px (+ = right eye lower). The
corrected eye samples the stored one at S, so a single inverse-mapped warp (cv2.warpAffine,
cubic) does the correction, the horizontal shift, a crop and any resize at once.
"""

from __future__ import annotations

import math

import numpy as np


def correction_matrix(
    vertical_px: float, roll_deg: float, scale_pct: float, eye_width_px: int, eye_height_px: int, inverse: bool = False
) -> np.ndarray:
    """3x3 map (display coordinates) from the corrected view's point Q to the stored view's point S.

    ``inverse``: the map of the opposite correction (a swapped shot: the measures are of the other eye).
    """
    r = math.radians(roll_deg)
    rotation = (1.0 + scale_pct / 100.0) * np.array([[math.cos(r), math.sin(r)], [-math.sin(r), math.cos(r)]])
    centre = np.array([eye_width_px / 2.0, eye_height_px / 2.0])
    matrix = np.eye(3)
    matrix[:2, :2] = rotation
    matrix[:2, 2] = centre - rotation @ centre + np.array([0.0, vertical_px])
    return np.linalg.inv(matrix) if inverse else matrix


def corrected_hit_affine(
    hit_matrix: np.ndarray, correction: np.ndarray, source_size: tuple[int, int], eye_width_px: int, eye_height_px: int
) -> np.ndarray:
    """2x3 output-pixel -> stored-pixel map: render/hit.py's ``hit_affine`` (to the corrected view's pixels), then
    ``correction``.
    """
    w_in, h_in = source_size
    to_display = np.array(
        [
            [eye_width_px / w_in, 0.0, 0.5 * eye_width_px / w_in],
            [0.0, eye_height_px / h_in, 0.5 * eye_height_px / h_in],
            [0.0, 0.0, 1.0],
        ]
    )
    hit = np.vstack([hit_matrix, [0.0, 0.0, 1.0]])
    return (np.linalg.inv(to_display) @ correction @ to_display @ hit)[:2]
