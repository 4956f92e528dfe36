"""PNG files of the report's pictures (8-bit RGB), deflated by ISA-L (the isal package).

The report writes one picture per flagged shot, so its PNG encoder is most of a shot sheet's cost. A PNG is three
chunks around a zlib stream (W3C PNG, 3rd edition): each row is filtered against the one above ("up"), which turns the
sheets' flat fields and plot backgrounds into runs of zeros, and ISA-L's deflate at its level 1 compresses them. On a
1650x880 shot sheet: 8 ms and 411 KiB, against 44 ms and 406 KiB through OpenCV's libpng at zlib level 1 and the same
filter (2-core x86_64, 2026-12-24). The pixels are the same: PNG is lossless.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np
from isal import isal_zlib

SIGNATURE = b"\x89PNG\r\n\x1a\n"
DEFLATE_LEVEL = 1
"""ISA-L's levels run 0-3; 1 is as small as zlib's level 1 on the shot sheets at a fifth of its time."""
FILTER_UP = 2
"""The PNG row filter that stores each byte as its difference from the byte above."""


def png_bytes(rgb: np.ndarray) -> bytes:
    """An H x W x 3 uint8 RGB picture as a PNG file's bytes (8 bits a channel, no interlace)."""
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3 or 0 in rgb.shape:
        raise ValueError(f"png_bytes takes an H x W x 3 uint8 RGB picture, not {rgb.dtype} {rgb.shape}")
    height, width, _ = rgb.shape
    samples = np.ascontiguousarray(rgb).reshape(height, 3 * width)
    rows = np.empty((height, 1 + 3 * width), dtype=np.uint8)
    rows[:, 0] = FILTER_UP
    rows[0, 1:] = samples[0]  # the row above the first is zeros
    np.subtract(samples[1:], samples[:-1], out=rows[1:, 1:])  # uint8: modulo 256, as the filter is defined
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8-bit depth, colour type 2 (RGB)
    return b"".join(
        (
            SIGNATURE,
            _chunk(b"IHDR", header),
            _chunk(b"IDAT", isal_zlib.compress(rows.data, DEFLATE_LEVEL)),
            _chunk(b"IEND", b""),
        )
    )


def _chunk(kind: bytes, data: bytes) -> bytes:
    """One chunk: length, type, data, and the CRC-32 of type and data."""
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(data, zlib.crc32(kind)))
