"""The per-frame colour measure's formulas (qc/colour_difference.py) against colour-science and against the
published CIEDE2000 test pairs."""

from __future__ import annotations

import colour
import numpy as np
import pytest

from comfortkit.qc.colour_difference import delta_e_2000, linear_srgb_to_lab, srgb_eotf

SHARMA_PAIRS = [
    ((50.0, 2.6772, -79.7751), (50.0, 0.0, -82.7485), 2.0425),
    ((50.0, 3.1571, -77.2803), (50.0, 0.0, -82.7485), 2.8615),
    ((50.0, 0.0, 0.0), (50.0, -1.0, 2.0), 2.3669),
    ((50.0, 2.5, 0.0), (73.0, 25.0, -18.0), 27.1492),
    ((50.0, 2.5, 0.0), (50.0, 0.0, -2.5), 4.3065),
    ((60.2574, -34.0099, 36.2677), (60.4626, -34.1751, 39.4387), 1.2644),
    ((90.8027, -2.0831, 1.441), (91.1528, -1.6435, 0.0447), 1.4441),
]
"""(Lab 1, Lab 2, ΔE00) from Sharma, Wu & Dalal (2005), Table 1: the hue wrap-around, grey and rotation cases."""


def sample_colours(count: int = 5000) -> tuple[np.ndarray, np.ndarray]:
    """Two sets of linear sRGB colours (..., 3): random, a close copy, and blacks and greys in both."""
    rng = np.random.default_rng(3)
    encoded = rng.random((count, 3))
    encoded[:50] = 0.0
    encoded[50:100] = encoded[50:100, :1]  # greys: chroma 0, hue undefined
    nearby = np.clip(encoded + rng.normal(0, 0.04, encoded.shape), 0, 1)
    nearby[:100] = encoded[:100]
    return srgb_eotf(encoded), srgb_eotf(nearby)


def test_the_eotf_and_cielab_agree_with_colour_science():
    encoded = np.linspace(0, 1, 1001)
    assert np.abs(srgb_eotf(encoded) - colour.models.eotf_sRGB(encoded)).max() < 1e-12
    linear, _ = sample_colours()
    reference = colour.XYZ_to_Lab(colour.RGB_to_XYZ(linear, "sRGB", apply_cctf_decoding=False))
    assert np.abs(linear_srgb_to_lab(linear) - reference).max() < 1e-9
    white = linear_srgb_to_lab(np.ones(3))
    assert white == pytest.approx([100.0, 0.0, 0.0], abs=0.01)


def test_ciede2000_agrees_with_colour_science_and_the_published_pairs():
    first, second = (linear_srgb_to_lab(v) for v in sample_colours())
    reference = colour.delta_E(first, second, method="CIE 2000")
    assert np.abs(delta_e_2000(first, second) - reference).max() < 1e-9
    for lab_1, lab_2, expected in SHARMA_PAIRS:
        assert float(delta_e_2000(np.array(lab_1), np.array(lab_2))) == pytest.approx(expected, abs=1e-4)
        assert float(delta_e_2000(np.array(lab_2), np.array(lab_1))) == pytest.approx(expected, abs=1e-4)
