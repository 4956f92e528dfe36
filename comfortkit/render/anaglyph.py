"""Anaglyphs: two 8-bit RGB views mixed by a 3x6 matrix into one image (STEREO.md §5).

Gamma-space methods reproduce FFmpeg's ``stereo3d`` filter (libavfilter/vf_stereo3d.c) bit for
bit: 16.16 fixed-point coefficients on gamma-encoded RGB, ``out = clip((Σ c·v) >> 16, 0, 255)``
(an arithmetic shift: the floor). Rows are output R, G, B; columns left R, G, B, right R, G, B.
The matrices are those of FFmpeg 7+/8/9 (checked against its binary in tests/test_anaglyph.py):
``arcd`` and ``aybd`` were re-derived there from Dubois' published least-squares matrices.

``dubois-linear`` applies Bino's red/cyan Dubois matrix in linear light instead (sRGB decode,
mix, clip, encode; colour-science): the two Dubois variants differ by about 14/255 per channel.
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

from comfortkit.errors import UserError

FIXED_POINT_MATRICES: dict[str, np.ndarray] = {
    name: np.array(rows, dtype=np.int64)
    for name, rows in {
        # FFmpeg arcd: red/cyan Dubois
        "dubois": [[29884, 32768, 11534, -2818, -5767, -131],
                   [-2621, -2490, -1049, 24773, 48103, -1180],
                   [-983, -1376, -328, -4719, -7406, 80347]],
        # FFmpeg arch: red/cyan half colour (left luma in red, right green and blue as they are)
        "half-color": [[19595, 38470, 7471, 0, 0, 0],
                       [0, 0, 0, 0, 65536, 0],
                       [0, 0, 0, 0, 0, 65536]],
        # FFmpeg arcg: red/cyan gray (BT.601 luma of each eye)
        "gray": [[19595, 38470, 7471, 0, 0, 0],
                 [0, 0, 0, 19595, 38470, 7471],
                 [0, 0, 0, 19595, 38470, 7471]],
        # FFmpeg agmd: green/magenta Dubois
        "green-magenta": [[-4063, -10354, -2556, 34669, 46203, 1573],
                          [18612, 43778, 9372, -1049, -983, -4260],
                          [-983, -1769, 1376, 590, 4915, 61407]],
        # FFmpeg aybd: yellow/blue (amber/blue, ColorCode) Dubois
        "yellow-blue": [[69599, -13435, 19595, -1048, -8061, -1114],
                        [-1704, 59507, 4456, 393, 4063, -1114],
                        [-2490, -11338, 1442, 6160, 12124, 59703]],
    }.items()
}
FFMPEG_NAMES = {"dubois": "arcd", "half-color": "arch", "gray": "arcg", "green-magenta": "agmd", "yellow-blue": "aybd"}
"""Our method name -> FFmpeg stereo3d output format."""

BINO_LINEAR_DUBOIS = np.array([[0.437, 0.449, 0.164, -0.011, -0.032, -0.007],
                               [-0.062, -0.062, -0.024, 0.377, 0.761, 0.009],
                               [-0.048, -0.050, -0.017, -0.026, -0.093, 1.234]], dtype=np.float32)
"""Dubois' red/cyan least-squares matrix on linear RGB, as Bino applies it."""

METHODS = (*FIXED_POINT_MATRICES, "dubois-linear")

_PARTIAL_SHIFT_BITS = 9
"""Each eye's partial sum is formed in units of 2^9/2^16 = 1/128 of an output level (fits uint16)."""
_LEVEL_UNITS = 1 << (16 - _PARTIAL_SHIFT_BITS)


def anaglyph(left: np.ndarray, right: np.ndarray, method: str = "dubois") -> np.ndarray:
    """One HxWx3 uint8 RGB anaglyph from the left and right uint8 RGB views (same size)."""
    if method not in METHODS:
        raise UserError(f"Unknown anaglyph method '{method}'; choose one of: {', '.join(METHODS)}.")
    if left.shape != right.shape or left.ndim != 3 or left.shape[2] != 3:
        raise ValueError(f"views must be two HxWx3 arrays of one size, not {left.shape} and {right.shape}")
    if method == "dubois-linear":
        return _linear_light(left, right)
    return fixed_point_anaglyph(left, right, FIXED_POINT_MATRICES[method])


def fixed_point_anaglyph(left: np.ndarray, right: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``clip((matrix · [left, right]) >> 16)`` exactly, as FFmpeg's ``ana_convert``.

    Fast path: each eye's 3x3 part runs through OpenCV's SIMD ``transform`` on uint16, giving
    its partial sum in 1/128 of an output level (plus an offset that keeps it >= 0) to within
    ±1/2 unit; where that uncertainty could change the floor (about 2 % of values) the exact
    integer sum is computed instead.
    """
    scale = 1.0 / (1 << _PARTIAL_SHIFT_BITS)
    left_part, right_part = matrix[:, :3], matrix[:, 3:]
    negative = lambda part: np.ceil(-np.minimum(part, 0).sum(axis=1) * 255 * scale) + 1  # noqa: E731
    left_offset = negative(left_part)
    bias = float((left_offset + negative(right_part)).max())  # the same for every channel
    partials = [cv2.transform(view.astype(np.uint16), np.c_[part * scale, offset])
                for view, part, offset in ((left, left_part, left_offset), (right, right_part, bias - left_offset))]
    result = _floor_levels(partials, bias, 1)
    differs = cv2.compare(_floor_levels(partials, bias, -2), result, cv2.CMP_NE)
    for channel in np.flatnonzero((matrix % (1 << _PARTIAL_SHIFT_BITS) == 0).all(axis=1)):
        differs[:, :, channel] = 0  # rows of whole units are exact
    found = cv2.findNonZero(differs.reshape(differs.shape[0], -1))  # (x, y) of values, much faster than numpy
    if found is not None:
        found = found.reshape(-1, 2).astype(np.int64)
        unsure = found[:, 1] * differs.shape[1] * 3 + found[:, 0]
        pixel, channel = np.divmod(unsure, 3)
        values = np.concatenate([left.reshape(-1, 3)[pixel], right.reshape(-1, 3)[pixel]], axis=1).astype(np.int64)
        exact = np.einsum("ij,ij->i", values, matrix[channel]) >> 16
        result.reshape(-1)[unsure] = np.clip(exact, 0, 255)
    return result


def _floor_levels(partials: list[np.ndarray], bias: float, delta: int) -> np.ndarray:
    """``floor((left + right - bias + delta) / 128)`` saturated to uint8, for integer-valued partials."""
    beta = (delta - bias - (_LEVEL_UNITS - 1) / 2.0) / _LEVEL_UNITS  # never a rounding tie
    return cv2.addWeighted(partials[0], 1.0 / _LEVEL_UNITS, partials[1], 1.0 / _LEVEL_UNITS, beta, dtype=cv2.CV_8U)


@lru_cache(maxsize=1)
def _srgb_tables() -> tuple[np.ndarray, np.ndarray]:
    """sRGB decode table (256 levels -> linear float32) and encode table (65536 linear steps -> uint8)."""
    import colour

    decode = colour.models.eotf_sRGB(np.arange(256) / 255.0).astype(np.float32)
    encode = np.rint(colour.models.eotf_inverse_sRGB(np.arange(65536) / 65535.0) * 255.0).astype(np.uint8)
    return decode, encode


def _linear_light(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Bino's Dubois in linear light: decode sRGB, mix, clip to [0, 1], encode (IEC 61966-2-1)."""
    decode, encode = _srgb_tables()
    mixed = cv2.transform(decode[left], BINO_LINEAR_DUBOIS[:, :3]) + cv2.transform(decode[right], BINO_LINEAR_DUBOIS[:, 3:])
    index = np.rint(np.clip(mixed, 0.0, 1.0) * 65535.0).astype(np.uint16)
    return encode[index]
