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

STRIP_ROWS = 16
"""Rows converted at a time, so that one strip's float32 scratch stays in the CPU cache."""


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
    """``clip((matrix · [left, right]) >> 16, 0, 255)`` exactly, as FFmpeg's ``ana_convert``, in float32 SIMD.

    Exact by construction: with v' = v - 128, each eye's ``X = Σ (c/512) v'`` and their sum
    ``A = X_L + X_R + Σc/4 - 16384`` (the constant rides in the right eye's transform) lie on the
    2^-9 grid and, for every shipped matrix row (Σ|c|/4 plus the constant < 2^15), below 2^15 in
    magnitude at every step: 24 significant bits, so float32 rounds nothing. ``A/128 = S/65536 -
    128``; ``round(A/128 - 1/2 + 2^-17)`` saturated to int8 is the floor minus 128 (exact: below 128
    in magnitude it needs 24 bits, never a tie), and an XOR with 0x80 gives the uint8 level. The
    tests check every corner of the value cube, where the sums are largest. Strips of STRIP_ROWS
    rows keep the float32 scratch in cache.
    """
    coefficients = matrix.astype(np.float64)
    left_part = (coefficients[:, :3] / 512.0).astype(np.float32)
    right_part = np.c_[coefficients[:, 3:] / 512.0, coefficients.sum(axis=1) / 4.0 - 16384.0].astype(np.float32)
    height, width = left.shape[:2]
    rows = min(STRIP_ROWS, height)
    centred_left, centred_right, total = (np.empty((rows, width, 3), np.float32) for _ in range(3))
    signed = np.empty((rows, width, 3), np.int8)
    result = np.empty(left.shape, np.uint8)
    centre = (128.0, 128.0, 128.0, 0.0)
    for top in range(0, height, rows):
        n = min(rows, height - top)
        a, b, x, o = centred_left[:n], centred_right[:n], total[:n], signed[:n]
        cv2.subtract(left[top : top + n], centre, dst=a, dtype=cv2.CV_32F)
        cv2.subtract(right[top : top + n], centre, dst=b, dtype=cv2.CV_32F)
        cv2.transform(a, left_part, dst=x)
        cv2.transform(b, right_part, dst=a)
        cv2.add(x, a, dst=x)
        cv2.addWeighted(x, 1.0 / 128.0, x, 0.0, 2.0**-17 - 0.5, dst=o, dtype=cv2.CV_8S)
        cv2.bitwise_xor(o.view(np.uint8), (128, 128, 128, 0), dst=result[top : top + n])
    return result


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
