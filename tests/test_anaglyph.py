"""Anaglyph parity with FFmpeg's stereo3d filter (an independent GPL binary from imageio-ffmpeg) on real frames."""

import subprocess

import av
import numpy as np
import pytest

from comfortkit.errors import UserError
from comfortkit.render.anaglyph import anaglyph
from comfortkit.render.anaglyph_methods import METHODS

FFMPEG_METHODS = [name for name, method in METHODS.items() if method.ffmpeg_name]
FIXED_POINT_METHODS = [name for name, method in METHODS.items() if method.fixed_point]
LINEAR_METHODS = [name for name, method in METHODS.items() if method.linear]


def ffmpeg_stereo3d(left: np.ndarray, right: np.ndarray, mode: str) -> np.ndarray:
    """FFmpeg's ``stereo3d=sbsl:<mode>`` on raw RGB24 in and out (no YUV conversion)."""
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    height, width = left.shape[:2]
    packed = np.ascontiguousarray(np.concatenate([left, right], axis=1))
    done = subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-v",
            "error",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-s",
            f"{2 * width}x{height}",
            "-i",
            "-",
            "-vf",
            f"stereo3d=sbsl:{mode}",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "rgb24",
            "-",
        ],
        input=packed.tobytes(),
        capture_output=True,
        check=True,
    )
    return np.frombuffer(done.stdout, np.uint8).reshape(height, width, 3)


@pytest.fixture(scope="module")
def real_views(congo_tb):
    """(left, right) RGB views of two frames of real top-bottom stereo footage, plus one random pair."""
    views = []
    with av.open(str(congo_tb)) as container:
        for index, frame in enumerate(container.decode(video=0)):
            if index in (30, 150):
                rgb = frame.to_ndarray(format="rgb24")
                half = rgb.shape[0] // 2
                views.append((rgb[:half], rgb[half : 2 * half]))
            if index >= 150:
                break
    rng = np.random.default_rng(7)
    views.append(tuple(rng.integers(0, 256, (64, 96, 3), dtype=np.uint8) for _ in range(2)))
    return views


@pytest.mark.parametrize("method", METHODS)
def test_every_method_gives_an_image_mixed_from_both_eyes(real_views, method):
    left, right = real_views[0]
    picture = anaglyph(left, right, method)
    assert picture.dtype == np.uint8 and picture.shape == left.shape
    assert not np.array_equal(anaglyph(255 - left, right, method), picture)
    assert not np.array_equal(anaglyph(left, 255 - right, method), picture)


@pytest.mark.parametrize("method", FFMPEG_METHODS)
def test_gamma_methods_match_ffmpeg_stereo3d(real_views, method):
    for left, right in real_views:
        ours = anaglyph(left, right, method).astype(int)
        theirs = ffmpeg_stereo3d(left, right, METHODS[method].ffmpeg_name).astype(int)
        assert np.abs(ours - theirs).max() <= 1
        assert (ours == theirs).mean() == 1.0  # in fact bit-exact


@pytest.mark.parametrize("method", FIXED_POINT_METHODS)
def test_gamma_methods_equal_the_integer_formula_at_the_extremes(method):
    # every corner of the 6-D value cube (where the float32 partial sums are largest), plus random values
    corners = ((np.arange(64)[:, None] >> np.arange(6)) & 1) * 255
    values = np.concatenate([corners, np.random.default_rng(3).integers(0, 256, (4096 - 64, 6))]).astype(np.uint8)
    left, right = values[:, :3].reshape(64, 64, 3), values[:, 3:].reshape(64, 64, 3)
    matrix = np.array(METHODS[method].fixed_point, dtype=np.int64)
    expected = np.clip((values.astype(np.int64) @ matrix.T) >> 16, 0, 255).reshape(64, 64, 3)
    assert np.array_equal(anaglyph(left, right, method), expected)
    tiles = (13, 11, 1)  # 832x704 px: converted in two halves on two threads, split mid-tile
    assert np.array_equal(anaglyph(np.tile(left, tiles), np.tile(right, tiles), method), np.tile(expected, tiles))


@pytest.mark.parametrize("method", LINEAR_METHODS)
def test_linear_light_methods_follow_colour_science(real_views, method):
    import colour

    left, right = real_views[0]
    left, right = left[::8, ::8].copy(), right[::8, ::8].copy()
    linear = np.concatenate([colour.models.eotf_sRGB(v / 255.0) for v in (left, right)], axis=2)
    mixed = np.clip(linear @ np.array(METHODS[method].linear, dtype=np.float32).T.astype(np.float64), 0.0, 1.0)
    expected = np.rint(colour.models.eotf_inverse_sRGB(mixed) * 255.0)
    assert np.abs(anaglyph(left, right, method).astype(int) - expected).max() <= 1


def test_linear_light_dubois_differs_from_gamma_dubois(real_views):
    left, right = real_views[0]
    linear, gamma = anaglyph(left, right, "dubois-linear").astype(int), anaglyph(left, right, "dubois").astype(int)
    assert np.abs(linear - gamma).mean() > 2.0


def test_unknown_method_is_a_user_error():
    view = np.zeros((4, 4, 3), np.uint8)
    with pytest.raises(UserError, match="anaglyph method"):
        anaglyph(view, view, "red-green")
