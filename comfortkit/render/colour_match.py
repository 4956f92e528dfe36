"""Colour matching of the right eye to the left: a per-channel gain and offset in linear light, as an 8-bit look-up
table.
"""

from __future__ import annotations

import cv2
import numpy as np


def colour_lut(gain_rgb: tuple[float, float, float], offset_rgb: tuple[float, float, float]) -> np.ndarray:
    """256 x 1 x 3 uint8 table: sRGB-decode each level, ``gain * linear + offset`` per channel, clip to 0..1, encode
    (IEC 61966-2-1).
    """
    import colour

    linear = colour.models.eotf_sRGB(np.arange(256, dtype=np.float64) / 255.0)[:, None]
    matched = np.clip(linear * np.asarray(gain_rgb)[None, :] + np.asarray(offset_rgb)[None, :], 0.0, 1.0)
    return np.clip(np.rint(colour.models.eotf_inverse_sRGB(matched) * 255.0), 0, 255).astype(np.uint8)[:, None, :]


def apply_lut(view_rgb: np.ndarray, lut: np.ndarray) -> np.ndarray:
    """``view_rgb`` (uint8, H x W x 3) through a colour_lut table."""
    return cv2.LUT(view_rgb, lut)
