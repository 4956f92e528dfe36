"""Anaglyphs: two 8-bit RGB views mixed by a 3x6 matrix into one image (docs/science.md §5).

The methods and their matrices are listed in ``anaglyph_methods.METHODS``. Gamma-space methods
reproduce FFmpeg's ``stereo3d`` filter (libavfilter/vf_stereo3d.c) bit for bit: 16.16 fixed-point
coefficients on gamma-encoded RGB, ``out = clip((Σ c·v) >> 16, 0, 255)`` (an arithmetic shift: the
floor). Linear-light methods (``dubois-linear``: Bino's red/cyan Dubois) decode sRGB, mix, clip and
encode (colour-science): the two Dubois variants differ by about 14/255 per channel.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache

import cv2
import numpy as np

from comfortkit.choices import lookup
from comfortkit.render.anaglyph_methods import METHODS
from comfortkit.runtime.interrupts import deferred

STRIP_ROWS = 16
"""Rows converted at a time, so that one strip's float32 scratch stays in the CPU cache."""
PARALLEL_MIN_PIXELS = 500_000
"""Views at least this large (about 960x540) are converted on two threads."""


def anaglyph(left: np.ndarray, right: np.ndarray, method: str = "dubois") -> np.ndarray:
    """One HxWx3 uint8 RGB anaglyph from the left and right uint8 RGB views (same size)."""
    chosen = lookup(METHODS, method, "anaglyph method")
    if left.shape != right.shape or left.ndim != 3 or left.shape[2] != 3:
        raise ValueError(f"views must be two HxWx3 arrays of one size, not {left.shape} and {right.shape}")
    if chosen.linear is not None:
        return linear_light_anaglyph(left, right, np.array(chosen.linear, dtype=np.float32))
    return fixed_point_anaglyph(left, right, np.array(chosen.fixed_point, dtype=np.int64))


def fixed_point_anaglyph(left: np.ndarray, right: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``clip((matrix · [left, right]) >> 16, 0, 255)`` exactly, as FFmpeg's ``ana_convert``, in float32 SIMD.

    Exact by construction: with v' = v - 128, each eye's ``X = Σ (c/512) v'`` and their sum
    ``A = X_L + X_R + Σc/4 - 16384`` (the constant rides in the right eye's transform) lie on the
    2^-9 grid and, for every shipped matrix row (Σ|c|/4 plus the constant < 2^15), below 2^15 in
    magnitude at every step: 24 significant bits, so float32 rounds nothing. ``A/128 = S/65536 -
    128``; ``round(A/128 - 1/2 + 2^-17)`` saturated to int8 is the floor minus 128 (exact: below 128
    in magnitude it needs 24 bits, never a tie), and an XOR with 0x80 gives the uint8 level. The
    tests check every corner of the value cube, where the sums are largest. Strips of STRIP_ROWS
    rows keep the float32 scratch in cache; views of PARALLEL_MIN_PIXELS or more are converted in
    two halves on two threads (OpenCV releases the GIL), as FFmpeg's filter runs on slice threads.
    """
    coefficients = matrix.astype(np.float64)
    left_part = (coefficients[:, :3] / 512.0).astype(np.float32)
    right_part = np.c_[coefficients[:, 3:] / 512.0, coefficients.sum(axis=1) / 4.0 - 16384.0].astype(np.float32)
    result = np.empty(left.shape, np.uint8)
    height = left.shape[0]
    if left.shape[0] * left.shape[1] < PARALLEL_MIN_PIXELS or height < 2 * STRIP_ROWS:
        _fixed_point_rows(left, right, left_part, right_part, result)
        return result
    middle = height // 2
    with deferred():  # a few ms: Ctrl-C waits for the halves rather than strand a thread's lock
        halves = [
            _pool().submit(_fixed_point_rows, left[a:b], right[a:b], left_part, right_part, result[a:b])
            for a, b in ((0, middle), (middle, height))
        ]
        for half in halves:
            half.result()
    return result


@lru_cache(maxsize=1)
def _pool() -> ThreadPoolExecutor:
    return ThreadPoolExecutor(max_workers=2, thread_name_prefix="comfortkit-anaglyph")


def _fixed_point_rows(
    left: np.ndarray, right: np.ndarray, left_part: np.ndarray, right_part: np.ndarray, result: np.ndarray
) -> None:
    """fixed_point_anaglyph of these rows into ``result``, a strip at a time."""
    height, width = left.shape[:2]
    rows = min(STRIP_ROWS, height)
    centred_left, centred_right, total = (np.empty((rows, width, 3), np.float32) for _ in range(3))
    signed = np.empty((rows, width, 3), np.int8)
    centre = (128.0, 128.0, 128.0, 0.0)
    for top in range(0, height, rows):
        n = min(rows, height - top)
        a, b, x, o = centred_left[:n], centred_right[:n], total[:n], signed[:n]
        # OpenCV's arithmetic takes a scalar (a 4-tuple) for either operand; its stubs take arrays only
        cv2.subtract(left[top : top + n], centre, dst=a, dtype=cv2.CV_32F)  # type: ignore[call-overload]
        cv2.subtract(right[top : top + n], centre, dst=b, dtype=cv2.CV_32F)  # type: ignore[call-overload]
        cv2.transform(a, left_part, dst=x)
        cv2.transform(b, right_part, dst=a)
        cv2.add(x, a, dst=x)
        cv2.addWeighted(x, 1.0 / 128.0, x, 0.0, 2.0**-17 - 0.5, dst=o, dtype=cv2.CV_8S)
        cv2.bitwise_xor(o.view(np.uint8), (128, 128, 128, 0), dst=result[top : top + n])  # type: ignore[call-overload]


@lru_cache(maxsize=1)
def _srgb_tables() -> tuple[np.ndarray, np.ndarray]:
    """sRGB decode table (256 levels -> linear float32) and encode table (65536 linear steps -> uint8)."""
    import colour

    decode = colour.models.eotf_sRGB(np.arange(256) / 255.0).astype(np.float32)
    encode = np.rint(colour.models.eotf_inverse_sRGB(np.arange(65536) / 65535.0) * 255.0).astype(np.uint8)
    return decode, encode


def linear_light_anaglyph(left: np.ndarray, right: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """The float32 3x6 ``matrix`` applied in linear light: decode sRGB, mix, clip to [0, 1], encode (IEC 61966-2-1)."""
    decode, encode = _srgb_tables()
    mixed = cv2.transform(decode[left], matrix[:, :3]) + cv2.transform(decode[right], matrix[:, 3:])
    index = np.rint(np.clip(mixed, 0.0, 1.0) * 65535.0).astype(np.uint16)
    return encode[index]
