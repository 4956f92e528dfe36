"""A long film's eye signals, measured in a process of their own (qc/signals_process.py): the same record as on the
views thread, through the analysis too, and a failure or an early end that leaves no process behind."""

from __future__ import annotations

import json

import numpy as np
import pytest

from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.groundtruth.synth import EyeDefects, Pan, ShotSpec, generate_clip
from comfortkit.io.open import open_stereo
from comfortkit.io.pairs import motorcycle
from comfortkit.io.video import DecodeLog
from comfortkit.qc import signals_process
from comfortkit.qc.motion import EyeSignals, eye_lumas
from comfortkit.qc.signals_process import EyeSignalsProcess, eye_signals

PAN = Pan(horizontal_px_per_frame=3.0, vertical_px=3.0, period_frames=24.0)
SHOT_FRAMES = 32


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    shots = [
        ShotSpec("motorcycle", SHOT_FRAMES, 40.0, pan=PAN),
        ShotSpec("motorcycle", SHOT_FRAMES, 40.0, pan=PAN, defects=EyeDefects(delay_frames=1.0)),
    ]
    return generate_clip(
        tmp_path_factory.mktemp("signals") / "pan_hsbs.mp4",
        shots,
        eye_width_px=640,
        eye_height_px=360,
        pairs={"motorcycle": motorcycle()},
        grain_sigma=2.0,
        grain_seed=0,
    )


@pytest.fixture(scope="module")
def views(clip):
    source = open_stereo(clip.path, layout="hsbs")
    frames = [(decoded.index, *eye_lumas(source, decoded)) for decoded in source.frames(DecodeLog())]
    return source, frames


def test_the_process_records_what_the_views_thread_records(views):
    source, frames = views
    on_thread = EyeSignals(source.eye_width_px, source.eye_height_px)
    in_process = EyeSignalsProcess(source.eye_width_px, source.eye_height_px)
    try:
        for frame in frames:
            on_thread.feed(*frame)
            in_process.feed(*frame)
        record = in_process.record()
    finally:
        in_process.close()
    assert record == json.loads(json.dumps(on_thread.record()))
    assert len(record["frames"]) == len(frames)
    assert np.nanmax(np.abs(np.array(record["dx_left_px"], dtype=float))) > 1.0  # the pan was measured


def test_a_long_films_analysis_measures_its_signals_in_the_process_with_the_same_outcome(clip, tmp_path, monkeypatch):
    def signals_of(cache: str) -> tuple[dict, list[float]]:
        settings = AnalysisSettings(layout="hsbs", cache_root=tmp_path / cache, cut_frames=(SHOT_FRAMES,))
        result = analyze(clip.path, settings)
        decode = result.cache.load_decode()
        assert decode is not None and decode.eye_signals is not None
        return decode.eye_signals, [shot.eye_delay_frames for shot in result.qc_shots]

    started = []
    original_init = EyeSignalsProcess.__init__

    def counted(self, *args):
        started.append(args)
        original_init(self, *args)

    on_thread = signals_of("thread")
    monkeypatch.setattr(signals_process, "SIGNALS_PROCESS_MIN_S", 0.0)  # the clip counts as a long film
    monkeypatch.setattr(EyeSignalsProcess, "__init__", counted)
    in_process = signals_of("process")
    assert started, "the analysis did not start the eye-signals process"
    assert in_process[0] == on_thread[0]
    np.testing.assert_array_equal(in_process[1], on_thread[1])
    assert abs(on_thread[1][1] - 1.0) < 0.25  # the late right eye is found


def test_a_failing_process_is_one_error_and_an_early_end_leaves_no_process(views):
    source, frames = views
    index, left, right = frames[1]
    failing = EyeSignalsProcess(source.eye_width_px, source.eye_height_px)
    failing.feed(*frames[0])
    failing.feed(index, left[:-8], right[:-8])  # views of another size than the frame before: the process fails
    with pytest.raises(RuntimeError, match="The eye-signals process failed: .*error"):
        failing.record()
    failing.close()
    with eye_signals(source.eye_width_px, source.eye_height_px, duration_s=3600.0) as left_early:
        assert isinstance(left_early, EyeSignalsProcess)
        left_early.feed(*frames[0])
    assert left_early._process.poll() is not None
