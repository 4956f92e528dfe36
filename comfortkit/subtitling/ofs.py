"""Blu-ray 3D offset sequences as "3D plane" (.ofs) files: the depth a disc's subtitle plane is shown at, per frame.

Layout (big-endian; as OFSExtractor's ``3dplanes.c`` writes it and SubtitleEdit's reader reads it): the magic
``89 4F 46 53 0D 0A 1A 0A``, version ``"0100"``, a 16-byte GUID, a byte whose high nibble is the frame-rate code
(FRAME_RATE_CODES) and low nibble the drop-frame flag, the number of rolls (1), two reserved bytes, then per roll a
marker byte, a 4-byte start timecode (0), a 4-byte frame count and one byte per frame: bits 0-6 the offset in px of a
1920 px wide view by which each eye's copy of the plane is shifted (the left eye's to the right, the right eye's to
the left), bit 7 set = behind the screen, 0x80 = no depth on that frame. Total parallax is twice the offset, so
comfortkit's d (%W) = ±2 x offset / 1920 x 100.
"""

from __future__ import annotations

import math
import struct
import uuid
from pathlib import Path

import numpy as np

from comfortkit.errors import UserError

MAGIC = b"\x89OFS\r\n\x1a\n"
VERSION = b"0100"
HEADER_BYTES = 41
VIEW_WIDTH_PX = 1920
"""The width of the view the offsets are in (a Blu-ray 3D's)."""
NO_OFFSET = 0x80
FRAME_RATE_CODES = {1: 24000 / 1001, 2: 24.0, 3: 25.0, 4: 30000 / 1001, 6: 50.0, 7: 60000 / 1001}
MAX_OFFSET_PX = 127


def frame_rate_code(fps: float) -> int:
    """The .ofs code of a Blu-ray frame rate (a UserError for a rate Blu-ray 3D has no code for)."""
    for code, rate in FRAME_RATE_CODES.items():
        if abs(rate - fps) < 0.01:
            return code
    rates = ", ".join(f"{r:.3f}" for r in FRAME_RATE_CODES.values())
    raise UserError(f"A 3D-plane (.ofs) file has no code for {fps:.3f} fps (Blu-ray rates: {rates}).")


def offset_byte(disparity_pct: float) -> int:
    """comfortkit's d (%W) as an offset byte, rounded towards the viewer (a cue is never put further back)."""
    offset = math.ceil(disparity_pct * VIEW_WIDTH_PX / 200.0 - 1e-9)
    offset = max(-MAX_OFFSET_PX, min(MAX_OFFSET_PX, offset))
    return offset if offset >= 0 else 0x80 | -offset


def disparity_of_byte(value: int) -> float:
    """An offset byte as comfortkit's d (%W); NaN for 0x80 (no depth)."""
    if value == NO_OFFSET:
        return math.nan
    offset = -(value & 0x7F) if value & 0x80 else value
    return 2.0 * offset * 100.0 / VIEW_WIDTH_PX


def ofs_bytes(disparity_pct: np.ndarray, fps: float) -> bytes:
    """A one-roll .ofs file of per-frame depths (%W; NaN: no depth, 0x80)."""
    code = frame_rate_code(fps)
    drop = 1 if code == 4 else 0
    guid = uuid.uuid4().bytes
    frames = bytes(NO_OFFSET if math.isnan(d) else offset_byte(float(d)) for d in disparity_pct)
    header = MAGIC + VERSION + guid + bytes([code << 4 | drop, 1, 0, 0])
    return header + bytes([0]) + struct.pack(">II", 0, len(frames)) + frames


def read_ofs(path: Path) -> tuple[float, np.ndarray]:
    """(fps, per-frame d in %W, NaN where no depth) of a .ofs file's first roll; the frame count is read big-endian,
    else little-endian with or without an 8-byte length after it (OFSExtractor's later writers), whichever fits the
    file's size."""
    data = path.read_bytes()
    if data[:8] != MAGIC or len(data) < HEADER_BYTES:
        raise UserError(f"'{path}' is not a 3D-plane (.ofs) file: it does not start with the OFS signature.")
    code = data[28] >> 4
    if code not in FRAME_RATE_CODES:
        raise UserError(
            f"'{path}': frame-rate code {code} is not one of a 3D-plane file's ({sorted(FRAME_RATE_CODES)})."
        )
    counts = (
        (struct.unpack(">I", data[37:41])[0], HEADER_BYTES),
        (struct.unpack("<I", data[37:41])[0], HEADER_BYTES),
        (struct.unpack("<I", data[37:41])[0], HEADER_BYTES + 8),
    )
    exact = [(n, start) for n, start in counts if start + n == len(data)]  # one roll
    fits = exact or [(n, start) for n, start in counts if 0 < n and start + n <= len(data)]  # more rolls follow
    if fits:
        count, start = fits[0]
        return FRAME_RATE_CODES[code], np.array([disparity_of_byte(b) for b in data[start : start + count]])
    raise UserError(f"'{path}': its frame count does not match its size; the file is cut short or not a 3D plane.")
