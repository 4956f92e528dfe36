"""Segments (segments.py) give exactly the single pass: boundaries on cuts, beside cuts and mid-shot;
local process workers, a pool worker killed mid-segment; reruns that redo only missing segments; a fallback to
one pass that says why."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import signal
import subprocess
import sys
import threading
import time

import psutil
import pytest

from comfortkit.analysis.run import analyze
from comfortkit.analysis.segment_plan import SinglePass, plan_segments
from comfortkit.analysis.segments import POOL_ATTEMPTS, SegmentedDecode
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.groundtruth.synth import ShotSpec, generate_clip
from comfortkit.io.open import open_stereo
from comfortkit.report.tables import write_summary, write_tables

SHOTS = [
    ShotSpec("tsukuba", 16, 10.0),
    ShotSpec("venus", 6, 20.0),
    ShotSpec("teddy", 18, 14.0),
    ShotSpec("tsukuba", 16, 4.0),
]
"""Cuts at 16, 22 (a 6-frame flash: PySceneDetect's shortest-shot filter decides) and 40; 56 frames."""


def shots_clip(tmp_path_factory, name: str, keyframe_interval: int):
    """SHOTS at 256x144 per eye, a keyframe every ``keyframe_interval`` frames."""
    return generate_clip(
        tmp_path_factory.mktemp("segments") / name,
        SHOTS,
        eye_width_px=256,
        eye_height_px=144,
        keyframe_interval=keyframe_interval,
    )


@pytest.fixture(scope="module")
def intra_clip(tmp_path_factory):
    """Every frame a keyframe, so a segment may start anywhere."""
    return shots_clip(tmp_path_factory, "intra.mp4", keyframe_interval=1)


@pytest.fixture(scope="module")
def gop_clip(tmp_path_factory):
    """A keyframe every 8 frames, B-frames in between (decode order differs from display order)."""
    return shots_clip(tmp_path_factory, "gop8.mp4", keyframe_interval=8)


def settings_for(cache_root) -> AnalysisSettings:
    return AnalysisSettings(analysis_fps=4.0, matching_width_px=160, cache_root=cache_root)


def outputs(clip_path, cache_root, out_dir, decode_pass=None, on_frame=None) -> dict[str, bytes]:
    """frames.csv, shots.csv, summary.json and the decode record of one analysis."""
    result = analyze(clip_path, settings_for(cache_root), on_frame=on_frame, decode_pass=decode_pass)
    write_tables(result, out_dir)
    write_summary(result, out_dir)
    files = {name: (out_dir / name).read_bytes() for name in ("frames.csv", "shots.csv", "summary.json")}
    return {**files, "decode": result.cache.load_decode()}


@pytest.fixture(scope="module")
def single_pass(intra_clip, tmp_path_factory):
    root = tmp_path_factory.mktemp("single")
    return outputs(intra_clip.path, root / "cache", root / "out")


@pytest.mark.parametrize(
    "starts",
    [(16, 22, 40), (15, 23, 39), (17, 21, 41), (8, 30, 47), (1, 55)],
    ids=["on-cuts", "before-cuts", "after-cuts", "mid-shot", "first-and-last-frame"],
)
def test_segment_boundaries_give_the_single_pass(intra_clip, single_pass, tmp_path, starts):
    segmented = outputs(intra_clip.path, tmp_path / "cache", tmp_path / "out", SegmentedDecode(starts=starts))
    assert segmented["decode"].cut_frames == single_pass["decode"].cut_frames and 16 in single_pass["decode"].cut_frames
    assert segmented == single_pass


def test_segments_of_a_coded_gop_and_a_process_pool(gop_clip, tmp_path):
    plan = plan_segments(open_stereo(gop_clip.path), 7)
    assert [s.first_frame for s in plan] == [0, 8, 16, 24, 32, 40, 48]  # every keyframe is a clean split
    single = outputs(gop_clip.path, tmp_path / "single", tmp_path / "a")
    pooled = outputs(gop_clip.path, tmp_path / "pooled", tmp_path / "b", SegmentedDecode(workers=2, starts=(8, 24, 40)))
    assert pooled == single
    rows = list(csv.DictReader(io.StringIO(single["frames.csv"].decode())))
    assert any(r["measured_frame"] != r["frame"] for r in rows), "still frames held within a GOP, by segments too"


def test_a_rerun_redoes_only_missing_segments(intra_clip, single_pass, tmp_path):
    cache_root = tmp_path / "cache"
    outputs(intra_clip.path, cache_root, tmp_path / "first", SegmentedDecode(starts=(20, 40)))
    (folder,) = [p for p in cache_root.iterdir() if p.is_dir()]
    (folder / "decode.json").unlink()
    kept = {p.name: p.stat().st_mtime_ns for p in folder.glob("segment_*.json")}
    lost = folder / "segment_0000020_0000020.json"
    lost.unlink()
    again = outputs(intra_clip.path, cache_root, tmp_path / "again", SegmentedDecode(starts=(20, 40)))
    assert again == single_pass
    after = {p.name: p.stat().st_mtime_ns for p in folder.glob("segment_*.json")}
    assert lost.name in after
    assert {name: t for name, t in after.items() if name != lost.name} == {
        name: t for name, t in kept.items() if name != lost.name
    }


def test_segments_start_only_at_clean_keyframes(gop_clip):
    from comfortkit.errors import UserError

    with pytest.raises(UserError, match="clean keyframes"):
        plan_segments(open_stereo(gop_clip.path), 2, starts=(12,))


def pool_workers(parent: psutil.Process) -> list[psutil.Process]:
    """The live processes of ``parent``'s forkserver: the process pool's workers."""
    workers = []
    for process in parent.children():
        try:
            if "forkserver" in " ".join(process.cmdline()):
                workers += [w for w in process.children() if w.status() != psutil.STATUS_ZOMBIE]
        except psutil.Error:  # gone (or a zombie) while looked at
            pass
    return workers


def test_a_pool_worker_killed_mid_segment_is_rerun_in_a_fresh_pool(intra_clip, single_pass, tmp_path):
    killed, first_pool, later = [], set(), set()

    def kill_a_worker(done: int, total: int) -> None:  # after the first of 14 segments: the others are running
        workers = pool_workers(psutil.Process())
        if not killed and done < total:
            first_pool.update(w.pid for w in workers)
            os.kill(workers[0].pid, signal.SIGKILL)
            workers[0].wait(timeout=10)
            killed.append(workers[0].pid)
        else:
            later.update(w.pid for w in workers)

    pooled = outputs(
        intra_clip.path,
        tmp_path / "cache",
        tmp_path / "out",
        SegmentedDecode(workers=2, starts=tuple(range(4, 56, 4))),
        on_frame=kill_a_worker,
    )
    assert len(killed) == 1 and not psutil.pid_exists(killed[0])
    assert later - first_pool, "the segments left did not run in a fresh pool"
    assert pooled == single_pass


def test_a_worker_dying_in_every_pool_is_one_sentence(intra_clip, tmp_path):
    env = os.environ | {"COMFORTKIT_CACHE_DIR": str(tmp_path / "cache")}
    command = [sys.executable, "-m", "comfortkit", "analyze", str(intra_clip.path), "-o", str(tmp_path / "out")]
    run = subprocess.Popen([*command, "--workers", "2"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    killed: set[int] = set()

    def kill_every_worker() -> None:
        command = psutil.Process(run.pid)
        while run.poll() is None:
            time.sleep(0.005)
            for worker in pool_workers(command):
                with contextlib.suppress(psutil.Error):
                    worker.send_signal(signal.SIGKILL)
                    killed.add(worker.pid)

    killer = threading.Thread(target=kill_every_worker, daemon=True)
    killer.start()
    _, stderr = run.communicate(timeout=120)
    killer.join()
    message = " ".join(stderr.decode().split())
    assert run.returncode == 2 and "Traceback" not in message, message
    assert (
        f"A worker process died (killed by a signal or out of memory) in each of {POOL_ATTEMPTS} process pools"
        in message
    )
    assert len(killed) >= POOL_ATTEMPTS and not (tmp_path / "out" / "summary.json").exists()


@pytest.fixture(scope="module")
def one_gop_clip(tmp_path_factory):
    """One keyframe (frame 0) for the whole clip: nowhere to start a second segment."""
    return shots_clip(tmp_path_factory, "one_gop.mp4", keyframe_interval=len(SHOTS) * 100)


@pytest.mark.slow  # a whole analysis in a subprocess
def test_a_film_segments_cannot_split_is_analysed_in_one_pass_with_a_warning(one_gop_clip, tmp_path):
    with pytest.raises(SinglePass, match="no clean keyframe"):
        plan_segments(open_stereo(one_gop_clip.path), 6)
    env = os.environ | {"COMFORTKIT_CACHE_DIR": str(tmp_path / "cache")}
    runs = {}
    for workers in ("1", "2"):
        out = tmp_path / f"workers_{workers}"
        command = [sys.executable, "-m", "comfortkit", "analyze", str(one_gop_clip.path), "-o", str(out)]
        run = subprocess.run(
            [*command, "--workers", workers, "--analysis-fps", "2", "--width", "128", "--sheets", "none"],
            env=env | {"COMFORTKIT_CACHE_DIR": str(tmp_path / f"cache_{workers}")},
            capture_output=True,
            text=True,
        )
        assert run.returncode == 0, run.stderr
        runs[workers] = (" ".join(run.stderr.split()), json.loads((out / "summary.json").read_text()), out)
    note = "analysed in one pass, not in segments: its 56 frames have no clean keyframe after the first"
    (stderr_1, summary_1, out_1), (stderr_2, summary_2, out_2) = runs["1"], runs["2"]
    assert [w for w in summary_2["warnings"] if w.startswith(note)] == summary_2["warnings"][-1:]
    assert f"warning: {note}" in stderr_2 and note not in stderr_1 and summary_1["warnings"] == []
    assert (out_1 / "shots.csv").read_bytes() == (out_2 / "shots.csv").read_bytes()
    assert (out_1 / "frames.csv").read_bytes() == (out_2 / "frames.csv").read_bytes()


def test_two_eye_files_are_one_pass_and_say_so(tmp_path):
    eye = generate_clip(tmp_path / "eye.mp4", SHOTS[:1], eye_width_px=256, eye_height_px=144)
    with pytest.raises(SinglePass, match="the eyes are in two files"):
        plan_segments(open_stereo(eye.path, "auto", eye.path, False), 6)


def test_an_mv_hevc_film_is_one_pass_and_says_so(mvhevc_spatial):
    with pytest.raises(SinglePass, match="MV-HEVC"):
        plan_segments(open_stereo(mvhevc_spatial), 6)


def test_a_variable_frame_rate_film_is_one_pass_and_says_so(intra_clip, tmp_path):
    from test_bad_files import vfr_copy

    vfr_copy(intra_clip.path, tmp_path / "vfr.mp4", "mp4")
    with pytest.raises(SinglePass, match="off the frame grid"):
        plan_segments(open_stereo(tmp_path / "vfr.mp4"), 6)


@pytest.mark.parametrize("cores,workers", [(1, 1), (2, 1), (3, 1), (8, 4), (16, 8)])
def test_the_default_worker_count_is_one_per_two_usable_cores(monkeypatch, cores, workers):
    import os

    from comfortkit.analysis.segment_plan import default_workers

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(cores)))
    assert default_workers() == workers
