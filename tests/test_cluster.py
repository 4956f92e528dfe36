"""Segments on a real Dask LocalCluster (2 worker processes): outputs identical to one process, even when
a worker is killed (SIGKILL, by its pid) in the middle of a segment; one sentence once a segment is out of tries."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest
from test_segments import SHOTS, outputs

from comfortkit.analysis.segments import SegmentedDecode
from comfortkit.errors import UserError
from comfortkit.groundtruth.synth import generate_clip

distributed = pytest.importorskip("distributed", reason="needs the cluster extra: pip install 'comfortkit[cluster]'")
dask = pytest.importorskip("dask")
LOCAL_CLUSTER = {"n_workers": 2, "threads_per_worker": 1, "processes": True, "dashboard_address": ":0"}
"""2 worker processes; the dashboard on any free port (None would still take 8787, which another run may hold)."""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(**LOCAL_CLUSTER) as local:
        yield local


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    return generate_clip(
        tmp_path_factory.mktemp("cluster") / "gop8.mp4", SHOTS, eye_width_px=256, eye_height_px=144, keyframe_interval=8
    )


@pytest.fixture(scope="module")
def single_pass(clip, tmp_path_factory):
    root = tmp_path_factory.mktemp("single")
    return outputs(clip.path, root / "cache", root / "out")


def test_a_cluster_run_is_the_single_pass(cluster, clip, single_pass, tmp_path):
    run = outputs(
        clip.path,
        tmp_path / "cache",
        tmp_path / "out",
        SegmentedDecode(scheduler=cluster.scheduler_address, starts=(8, 24, 40)),
    )
    assert run == single_pass


def run_killing_a_busy_worker(address: str, analysis) -> tuple[dict, bool]:
    """``analysis()`` in a thread while the first worker seen running a segment is killed (SIGKILL, by its pid):
    what it returned or raised, and whether a worker was killed."""
    outcome, killed = {}, False

    def run() -> None:
        try:
            outcome["result"] = analysis()
        except Exception as error:  # handed to the test
            outcome["error"] = error

    thread = threading.Thread(target=run)
    with distributed.Client(address, set_as_default=False) as client:
        pids = client.run(os.getpid)
        thread.start()
        deadline = time.monotonic() + 60
        while not killed and time.monotonic() < deadline and thread.is_alive():
            busy = [address for address, keys in client.processing().items() if keys and "analyse_segment" in str(keys)]
            if busy:
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed = True
            time.sleep(0.01)
        thread.join(timeout=120)
    assert not thread.is_alive()
    return outcome, killed


def test_a_worker_killed_mid_segment_is_replaced_and_the_outputs_are_the_same(cluster, clip, single_pass, tmp_path):
    starts = tuple(range(8, 56, 8))
    decode = SegmentedDecode(scheduler=cluster.scheduler_address, starts=starts)
    outcome, killed = run_killing_a_busy_worker(
        cluster.scheduler_address, lambda: outputs(clip.path, tmp_path / "cache", tmp_path / "out", decode)
    )
    assert killed, "no segment was seen running to kill its worker"
    assert outcome == {"result": single_pass}


@pytest.mark.slow  # a cluster whose workers fail every try
def test_a_segment_out_of_tries_is_one_sentence(clip, tmp_path):
    with (
        dask.config.set({"distributed.scheduler.allowed-failures": 0}),
        distributed.LocalCluster(**LOCAL_CLUSTER) as strict,
    ):
        decode = SegmentedDecode(scheduler=strict.scheduler_address, starts=tuple(range(8, 56, 8)))
        outcome, killed = run_killing_a_busy_worker(
            strict.scheduler_address, lambda: outputs(clip.path, tmp_path / "cache", tmp_path / "out", decode)
        )
    assert killed, "no segment was seen running to kill its worker"
    assert isinstance(outcome.get("error"), UserError), outcome
    assert "allowed-failures" in str(outcome["error"]) and not (tmp_path / "out" / "summary.json").exists()


def test_an_unreachable_scheduler_is_one_sentence():
    from comfortkit.analysis.cluster import connect

    with pytest.raises(UserError, match="Cannot reach the Dask scheduler"):
        connect("tcp://127.0.0.1:9", timeout_s=1.0)
