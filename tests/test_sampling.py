"""Adaptive temporal sampling (sampling.py): still stretches hold, drifting depth is matched, the error is bounded."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from comfortkit.analysis.run import analyze
from comfortkit.analysis.sampling import MAX_HELD, OFFSET_TOLERANCE_PCT, StillFrames
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.groundtruth.synth import Pan, ShotSpec, generate_clip, shipped_pair
from comfortkit.qc.motion import BLUR_PX


@pytest.fixture(scope="module")
def sampled(ground_truth_clip, tmp_path_factory):
    """The ground-truth clip (tsukuba still, venus drifting 1.56 %W forward, teddy still) analysed both ways."""
    root = tmp_path_factory.mktemp("sampling")
    return {
        mode: analyze(ground_truth_clip.path, AnalysisSettings(analysis_fps=8.0, sampling=mode, cache_root=root / mode))
        for mode in ("adaptive", "fixed")
    }


def test_still_shots_hold_and_the_drifting_shot_is_matched_at_every_due_frame(sampled):
    frames = sampled["adaptive"].frames
    held = frames.measured_frame != frames.frame
    assert held[frames.shot == 1].sum() >= 3 and held[frames.shot == 3].sum() >= 3
    assert not held[frames.shot == 2].any(), "the ZDP drifts all through shot 2: nothing may be held there"
    matched = set(frames.frame[~held].tolist())
    shot_of = dict(zip(frames.frame.tolist(), frames.shot.tolist()))
    for frame, source in zip(frames.frame[held].tolist(), frames.measured_frame[held].tolist()):
        assert source in matched and source < frame and shot_of[source] == shot_of[frame]
    runs = np.diff(np.flatnonzero(np.r_[True, ~held, True])) - 1  # held frames between matched ones
    assert runs.max() <= MAX_HELD
    assert np.array_equal(sampled["fixed"].frames.frame, frames.frame), "the same due frames, matched or held"


def test_held_frames_keep_the_error_against_ground_truth(sampled, ground_truth_clip):
    truth = {t.frame: t for t in ground_truth_clip.truth}
    for column in ("disp_p1_pct", "disp_p99_pct"):
        errors = {}
        for mode, analysis in sampled.items():
            frames = analysis.frames
            expected = np.array([getattr(truth[int(f)], column) for f in frames.frame])
            errors[mode] = np.abs(getattr(frames, column) - expected)
            assert np.median(errors[mode]) <= 0.05, f"{mode}: median |{column} error| {np.median(errors[mode]):.3f}"
        assert errors["adaptive"].max() <= errors["fixed"].max() + OFFSET_TOLERANCE_PCT
    for adaptive, fixed in zip(sampled["adaptive"].shots, sampled["fixed"].shots, strict=True):
        assert abs(adaptive.disp_p1_pct - fixed.disp_p1_pct) <= 0.05
        assert abs(adaptive.disp_p99_pct - fixed.disp_p99_pct) <= 0.05


@pytest.mark.slow  # a 1080p pan matched at every frame
def test_a_slow_pan_may_hold_frames_but_not_lose_accuracy(tmp_path):
    """A 0.5 px/frame pan with grain: the content hardly changes between due frames, nor do the depth measures."""
    shots = [ShotSpec("teddy", 48, 30.0, pan=Pan(0.5, 0.0)), ShotSpec("tsukuba", 48, 20.0, pan=Pan(0.5, 0.0))]
    clip = generate_clip(
        tmp_path / "pan.mp4", shots, eye_width_px=960, eye_height_px=540, grain_sigma=3.0, grain_seed=0
    )
    truth = {t.frame: t for t in clip.truth}
    runs = {
        mode: analyze(clip.path, AnalysisSettings(analysis_fps=8.0, sampling=mode, cache_root=tmp_path / mode))
        for mode in ("adaptive", "fixed")
    }
    frames = runs["adaptive"].frames
    assert (frames.measured_frame != frames.frame).any()
    for column in ("disp_p1_pct", "disp_p99_pct"):
        worst = {
            mode: np.abs(getattr(r.frames, column) - [getattr(truth[int(f)], column) for f in r.frames.frame]).max()
            for mode, r in runs.items()
        }
        assert worst["adaptive"] <= worst["fixed"] + OFFSET_TOLERANCE_PCT, worst
    for adaptive, fixed in zip(runs["adaptive"].shots, runs["fixed"].shots, strict=True):
        assert abs(adaptive.disp_p1_pct - fixed.disp_p1_pct) <= 0.05
        assert abs(adaptive.disp_p99_pct - fixed.disp_p99_pct) <= 0.05


def test_held_frames_do_not_count_the_eye_order_votes_twice(sampled):
    frames = sampled["adaptive"].frames
    held = frames.measured_frame != frames.frame
    assert (frames.order_votes_in[~held] > 0).all() and (frames.order_votes_in[held] == 0).all()
    assert np.isfinite(frames.vertical_px[held]).all(), "the geometry of a held frame is its matched frame's"


def _views(left: np.ndarray, shift_px: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The left view and the right one moved ``shift_px`` to the right, each with fresh grain (sigma 3 levels),
    blurred as qc.motion.eye_lumas gives them."""
    noise = np.random.default_rng(seed).normal(0, 3, (2, *left.shape))
    moved = cv2.warpAffine(left, np.float32([[1, 0, shift_px], [0, 1, 0]]), left.shape[::-1], flags=cv2.INTER_CUBIC)
    grainy = (np.clip(v + n, 0, 255).astype(np.uint8) for v, n in zip((left, moved), noise))
    return tuple(cv2.blur(v, (BLUR_PX, BLUR_PX)) for v in grainy)


def _decisions(shift_per_frame_px: float, keyframes=(0,), frames: int = 24, due_every: int = 3) -> list:
    pair = shipped_pair("teddy")
    luma = cv2.cvtColor(pair.left, cv2.COLOR_RGB2GRAY)
    small = cv2.resize(luma, (160, round(160 * luma.shape[0] / luma.shape[1])), interpolation=cv2.INTER_AREA)
    still = StillFrames(eye_width_px=960)
    return [
        still.feed(i, *_views(small, 4.0 + i * shift_per_frame_px, i), keyframe=i in keyframes, due=i % due_every == 0)
        for i in range(frames)
    ]


def test_a_grainy_still_view_holds_at_most_max_held_due_frames_in_a_row():
    due = _decisions(0.0)[::3]
    assert due == [None, 0, 0, 0, None, 12, 12, 12]


def test_a_drift_of_the_eyes_offset_beyond_the_tolerance_is_matched_every_time():
    """0.04 px a frame at 160 px is 0.24 px at 960 px: 0.075 %W between due frames, over OFFSET_TOLERANCE_PCT."""
    assert 0.04 * 6 * 3 / 960 * 100 > OFFSET_TOLERANCE_PCT
    assert _decisions(0.04)[::3] == [None] * 8


def test_a_keyframe_restarts_the_holding():
    """Segments start at keyframes: a frame is never held from one before the latest keyframe."""
    due = _decisions(0.0, keyframes=(0, 9))[::3]
    assert due == [None, 0, 0, None, 9, 9, 9, None]
