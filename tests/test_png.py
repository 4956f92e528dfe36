"""The report's PNG writer: lossless for any picture size and content, as two independent decoders read it."""

from __future__ import annotations

import io

import cv2
import numpy as np
import pytest
from PIL import Image

from comfortkit.report.png import png_bytes


@pytest.mark.parametrize("shape", [(1, 1, 3), (1, 7, 3), (5, 1, 3), (37, 53, 3), (880, 1650, 3)])
def test_png_reads_back_exactly(shape):
    rng = np.random.default_rng(sum(shape))
    noise = rng.integers(0, 256, shape, dtype=np.uint8)  # every byte difference modulo 256 between rows
    flat = np.full(shape, 255, dtype=np.uint8)
    flat[shape[0] // 2 :, :, 0] = 0  # a white field and an edge, as on a sheet
    for rgb in (noise, flat):
        data = png_bytes(rgb)
        assert np.array_equal(np.asarray(Image.open(io.BytesIO(data)).convert("RGB")), rgb)
        bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
        assert np.array_equal(bgr.reshape(rgb.shape)[..., ::-1], rgb)


def test_png_of_a_strided_view():
    rgb = np.random.default_rng(1).integers(0, 256, (40, 60, 3), dtype=np.uint8)
    view = rgb[::2, 5:45]  # strided: rows and columns skipped
    data = png_bytes(view)
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(data))), view)


def test_png_compresses_flat_fields():
    white = np.full((880, 1650, 3), 255, dtype=np.uint8)
    assert len(png_bytes(white)) < white.nbytes / 100


@pytest.mark.parametrize(
    "picture",
    [
        np.zeros((4, 4, 3), np.uint16),
        np.zeros((4, 4), np.uint8),
        np.zeros((4, 4, 4), np.uint8),
        np.zeros((0, 4, 3), np.uint8),
    ],
)
def test_png_refuses_what_it_does_not_write(picture):
    with pytest.raises(ValueError, match="H x W x 3 uint8 RGB"):
        png_bytes(picture)
