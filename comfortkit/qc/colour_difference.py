"""sRGB to CIELAB and the CIEDE2000 colour difference, in numpy: the three closed formulas the per-frame colour
measure needs (colour.py).

colour-science computes the same (tests/test_colour_difference.py checks these against it to 1e-9), but importing
it takes about 2 s of one core (it imports its plotting package, matplotlib and scipy with it), longer than the
colour measure of a whole film, and it holds the interpreter lock while the decoder and the matcher wait.
"""

from __future__ import annotations

import numpy as np

SRGB_TO_XYZ = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
"""Linear sRGB to CIE XYZ (Y of white = 1), the matrix of IEC 61966-2-1:1999 as colour-science uses it."""
D65_XY = (0.3127, 0.3290)
"""CIE 1931 2° chromaticity of D65, sRGB's white (IEC 61966-2-1)."""


def srgb_eotf(encoded: np.ndarray) -> np.ndarray:
    """Linear light of sRGB-encoded values in 0..1 (IEC 61966-2-1 piecewise EOTF)."""
    encoded = np.asarray(encoded, dtype=np.float64)
    return np.where(encoded <= 0.04045, encoded / 12.92, ((encoded + 0.055) / 1.055) ** 2.4)


def linear_srgb_to_lab(linear: np.ndarray) -> np.ndarray:
    """CIE 1976 L*a*b* (L* 0..100) of linear sRGB (..., 3), white D65 (CIE 15:2004 §8.2.1)."""
    x, y = D65_XY
    white = np.array([x / y, 1.0, (1.0 - x - y) / y])
    ratio = (np.asarray(linear, dtype=np.float64) @ SRGB_TO_XYZ.T) / white
    epsilon, kappa = 216 / 24389, 24389 / 27
    f = np.where(ratio > epsilon, np.cbrt(ratio), (kappa * ratio + 16) / 116)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]), 200 * (f[..., 1] - f[..., 2])], axis=-1)


def delta_e_2000(lab_1: np.ndarray, lab_2: np.ndarray) -> np.ndarray:
    """CIEDE2000 between two L*a*b* arrays (..., 3), k_L = k_C = k_H = 1 (CIE 142-2001; the formulas and the hue
    conventions of Sharma, Wu & Dalal 2005)."""
    l_1, a_1, b_1 = np.moveaxis(np.asarray(lab_1, dtype=np.float64), -1, 0)
    l_2, a_2, b_2 = np.moveaxis(np.asarray(lab_2, dtype=np.float64), -1, 0)
    c_bar_7 = ((np.hypot(a_1, b_1) + np.hypot(a_2, b_2)) / 2) ** 7
    g = 0.5 * (1 - np.sqrt(c_bar_7 / (c_bar_7 + 25.0**7)))
    a_p_1, a_p_2 = (1 + g) * a_1, (1 + g) * a_2
    c_p_1, c_p_2 = np.hypot(a_p_1, b_1), np.hypot(a_p_2, b_2)
    h_p_1 = np.degrees(np.arctan2(b_1, a_p_1)) % 360
    h_p_2 = np.degrees(np.arctan2(b_2, a_p_2)) % 360
    chroma_product = c_p_1 * c_p_2
    grey = chroma_product == 0
    hue_step = h_p_2 - h_p_1
    delta_h_p = np.where(grey, 0.0, hue_step - 360 * np.sign(hue_step) * (np.abs(hue_step) > 180))
    delta_big_h_p = 2 * np.sqrt(chroma_product) * np.sin(np.radians(delta_h_p / 2))
    hue_sum = h_p_1 + h_p_2
    far = np.abs(h_p_1 - h_p_2) > 180
    h_bar_p = np.where(grey, hue_sum, np.where(far, (hue_sum + np.where(hue_sum < 360, 360, -360)) / 2, hue_sum / 2))
    t = (
        1
        - 0.17 * np.cos(np.radians(h_bar_p - 30))
        + 0.24 * np.cos(np.radians(2 * h_bar_p))
        + 0.32 * np.cos(np.radians(3 * h_bar_p + 6))
        - 0.20 * np.cos(np.radians(4 * h_bar_p - 63))
    )
    c_bar_p = (c_p_1 + c_p_2) / 2
    c_bar_p_7 = c_bar_p**7
    rotation = (
        -np.sin(np.radians(60 * np.exp(-(((h_bar_p - 275) / 25) ** 2))))
        * 2
        * np.sqrt(c_bar_p_7 / (c_bar_p_7 + 25.0**7))
    )
    lightness_2 = ((l_1 + l_2) / 2 - 50) ** 2
    s_l = 1 + 0.015 * lightness_2 / np.sqrt(20 + lightness_2)
    s_c = 1 + 0.045 * c_bar_p
    s_h = 1 + 0.015 * c_bar_p * t
    chroma_term, hue_term = (c_p_2 - c_p_1) / s_c, delta_big_h_p / s_h
    return np.sqrt(((l_2 - l_1) / s_l) ** 2 + chroma_term**2 + hue_term**2 + rotation * chroma_term * hue_term)
