"""Eye delay on 1080p half-SBS under a pan and a tilt, where decimated luma views used to alias (a pan of 3 stored px
a frame flipped the sampling phase every frame and read clean shots as ±0.9 frames late), and its "not measured"."""

from __future__ import annotations

import math

import numpy as np
import pytest

from comfortkit.groundtruth.synth import EyeDefects, Pan, ShotSpec, generate_clip
from comfortkit.io.open import open_stereo
from comfortkit.io.pairs import motorcycle
from comfortkit.io.video import DecodeLog
from comfortkit.qc.eye_delay import MAX_SE_FRAMES, eye_delay
from comfortkit.qc.motion import EyeSignals, eye_lumas, signals_from_record

FRAMES = 32
PAN_AND_TILT = Pan(horizontal_px_per_frame=6.0, vertical_px=6.0, period_frames=24.0)
SHIFT_PX = 100.0
"""Δ putting about half of the scene behind the screen (motorcycle at 1920 px spans about 40-260 px)."""
SLOW = pytest.mark.slow  # the 1080p clip: 96 frames rendered, decoded and followed (test_qc measures a delay fast)
SHOTS = {
    "clean": ShotSpec("motorcycle", FRAMES, SHIFT_PX, pan=PAN_AND_TILT),
    "vertical +10 px": ShotSpec("motorcycle", FRAMES, SHIFT_PX, pan=PAN_AND_TILT, defects=EyeDefects(vertical_px=10.0)),
    "late": ShotSpec("motorcycle", FRAMES, SHIFT_PX, pan=PAN_AND_TILT, defects=EyeDefects(delay_frames=1.0)),
}


@pytest.fixture(scope="module")
def delays(tmp_path_factory):
    pairs = {"motorcycle": motorcycle()}
    clip = generate_clip(
        tmp_path_factory.mktemp("delay") / "pan_tilt_1080p_hsbs.mp4",
        list(SHOTS.values()),
        eye_width_px=1920,
        eye_height_px=1080,
        pairs=pairs,
        grain_sigma=2.0,
        grain_seed=0,
    )
    source = open_stereo(clip.path, layout="hsbs")
    signals = EyeSignals(source.eye_width_px, source.eye_height_px)
    for decoded in source.frames(DecodeLog()):
        signals.feed(decoded.index, *eye_lumas(source, decoded))
    series = signals_from_record(signals.record())
    out = {}
    for n, name in enumerate(SHOTS):
        inside = slice(n * FRAMES + 1, (n + 1) * FRAMES)  # the motion across a cut is not the shot's
        motion = {
            side: np.stack([series[f"dx_{side}_px"][inside], series[f"dy_{side}_px"][inside]], 1)
            for side in ("left", "right")
        }
        apart = np.sqrt(np.nanmean((motion["right"] - motion["left"]) ** 2))  # px/frame, the eyes' motions apart
        out[name] = eye_delay(motion["left"], motion["right"]), float(apart)
    return out


@SLOW
@pytest.mark.parametrize("name", ["clean", "vertical +10 px"])
def test_eyes_in_sync_read_in_sync(delays, name):
    delay, apart_px = delays[name]
    assert apart_px < 0.04, "one camera moves both eyes alike: their measured motions agree to hundredths of a px"
    assert abs(delay.frames) < 0.1 and delay.se_frames < MAX_SE_FRAMES, delay


@SLOW
def test_a_late_eye_reads_its_delay_with_a_standard_error_that_covers_it(delays):
    delay, _ = delays["late"]
    assert delay.frames == pytest.approx(1.0, abs=0.1)
    assert delay.se_frames < 0.05


def test_a_steady_pan_shows_no_delay_and_says_so():
    """Measured motion of a steady pan (6 px a frame across, still vertically, with a measure's scatter): any lag
    fits it, so the delay is not measured."""
    noise = np.random.default_rng(0).normal(0, 0.01, (4, 48))
    left = np.stack([6.0 + noise[0], noise[1]], axis=1)
    right = np.stack([6.0 + noise[2], noise[3]], axis=1)
    delay = eye_delay(left, right)
    assert math.isnan(delay.frames) and "changes too little" in delay.reason


def test_a_shake_that_repeats_within_the_search_is_ambiguous():
    """A shake of 4 frames' period, the right eye 2 frames late: lags of +2 and -2 fit alike."""
    t = np.arange(48)
    shake = np.stack([np.zeros(48), 3.0 * np.sin(np.pi * t / 2)], axis=1)
    noise = np.random.default_rng(1).normal(0, 0.01, shake.shape)
    delay = eye_delay(shake + noise, np.roll(shake, 2, axis=0) + noise[::-1])
    assert math.isnan(delay.frames) and "ambiguous" in delay.reason


def test_a_1080p_pictures_eye_views_are_180_rows_of_6_row_averages(tmp_path):
    """A 1080p picture's views average 6 luma rows where a 360p one's average 2: the same view of the picture as at the
    360p the QC matrix measures, and the eye signals cost no more at 1080p."""
    import cv2

    from comfortkit.qc.motion import BLUR_PX, THUMBNAIL_WIDTH_PX

    clip = generate_clip(
        tmp_path / "still.mp4",
        [ShotSpec("motorcycle", 1, SHIFT_PX)],
        eye_width_px=1920,
        eye_height_px=1080,
        pairs={"motorcycle": motorcycle()},
    )
    source = open_stereo(clip.path, layout="hsbs")
    decoded = next(iter(source.frames(DecodeLog())))
    left, right = eye_lumas(source, decoded)
    assert left.shape == right.shape == (180, THUMBNAIL_WIDTH_PX)
    plane = decoded.frame.planes[0]
    luma = np.frombuffer(plane, np.uint8).reshape(plane.height, plane.line_size)[:, : plane.width]
    blocks = luma[:, : THUMBNAIL_WIDTH_PX * 6].reshape(180, 6, THUMBNAIL_WIDTH_PX, 6)  # 960 stored px a half: 6 each
    expected = cv2.blur(np.rint(blocks.mean(axis=(1, 3))).astype(np.uint8), (BLUR_PX, BLUR_PX))
    assert np.abs(left.astype(int) - expected).max() <= 1, "the left half's area averages, blurred"


@pytest.mark.parametrize("rows, columns", [(2, 3), (4, 6), (8, 12), (3, 5), (2, 2), (1, 7)])
def test_block_means_are_the_values_of_an_area_resize(rows, columns):
    """The views' block means, summed with whole-array adds, are OpenCV's area resize by the same factors to the
    last level, on noise and on smooth ramps (where ties in the rounding are common), partial blocks at the edges
    left out."""
    import cv2

    from comfortkit.qc.motion import block_means

    rng = np.random.default_rng(rows * 100 + columns)
    height, width = 90 * rows + rows - 1, 60 * columns + columns - 1
    ramp = (np.add.outer(np.arange(height), 3 * np.arange(width)) % 256).astype(np.uint8)
    for plane in (rng.integers(0, 256, (height, width), dtype=np.uint8), ramp):
        expected = cv2.resize(plane[: 90 * rows, : 60 * columns], (60, 90), interpolation=cv2.INTER_AREA)
        np.testing.assert_array_equal(block_means(plane, rows, columns), expected)


def test_motion_started_from_the_previous_pair_is_the_fresh_estimate_and_a_keyframe_starts_afresh():
    """Each frame pair's Lucas-Kanade starts from the previous pair's motion (a steady camera: one or two steps) and
    settles where a start from phase correlation does, also across a jolt of speed; from a keyframe, where a segment
    starts decoding, it starts afresh, so segments measure what one pass does."""
    import cv2

    grey = cv2.cvtColor(motorcycle().left, cv2.COLOR_RGB2GRAY)
    picture = cv2.resize(grey, (480, 330), interpolation=cv2.INTER_AREA).astype(np.float32)
    speeds = [(0.4, 0.2)] * 8 + [(4.0, -1.5)] * 8  # px per frame of the views
    positions = np.cumsum([(0.0, 0.0), *speeds], axis=0)
    views = []
    for x, y in positions:  # the picture moved right by x and down by y, seen through a 160 x 180 window
        moved = cv2.warpAffine(picture, np.float32([[1, 0, x], [0, 1, y]]), picture.shape[::-1], cv2.INTER_LINEAR)
        view = np.clip(np.rint(moved[60:240, 100:260]), 0, 255).astype(np.uint8)
        views.append(cv2.blur(view, (5, 5)))

    def motion(keyframes: set[int]) -> np.ndarray:
        signals = EyeSignals(160, 180)  # eye px are view px here
        for index, view in enumerate(views):
            signals.feed(index, view, view, keyframe=index in keyframes)
        return np.array([signals.values["dx_left_px"], signals.values["dy_left_px"]]).T[1:]

    fresh, warm, from_keyframe = motion(set(range(len(views)))), motion(set()), motion({10})
    np.testing.assert_allclose(warm, fresh, atol=0.005)
    np.testing.assert_allclose(fresh, speeds, atol=0.05)
    assert (from_keyframe[10] == fresh[10]).all(), "the pair from keyframe 10 to 11 starts afresh"
    assert (from_keyframe[9] == warm[9]).all() and (from_keyframe[11:] != fresh[11:]).any()
