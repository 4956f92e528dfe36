"""kill -9 and SIGTERM during the analysis, the report and the rendering, then a rerun: no partial
file under a final name, no temporary left after the rerun, outputs identical to an uninterrupted run."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import av
import numpy as np
import pytest
from conftest import COMFORT

from comfortkit.groundtruth.synth import ShotSpec, generate_clip

pytestmark = pytest.mark.slow  # each test runs and kills whole analyses, renders and reports
ANALYSIS = ["--width", "480", "--analysis-fps", "24"]
RENDER = ["--preset", "ultrafast"]
TABLES = ["frames.csv", "shots.csv"]


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    """Three shots of 32 frames, half-SBS 480x270 per eye; every frame is matched (--analysis-fps 24)."""
    return generate_clip(
        tmp_path_factory.mktemp("kills") / "film.mp4",
        [ShotSpec("venus", 32, 30.0), ShotSpec("tsukuba", 32, 10.0), ShotSpec("teddy", 32, 30.0)],
        eye_width_px=480,
        eye_height_px=270,
    ).path


def command(kind: str, clip: Path, out: Path) -> list[str]:
    extra = ANALYSIS if kind == "analyze" else ANALYSIS + RENDER
    return [str(COMFORT), kind, str(clip), "-o", str(out), *extra]


def run(args: list[str], cache: Path) -> subprocess.CompletedProcess:
    result = subprocess.run(
        args, capture_output=True, text=True, env=os.environ | {"COMFORTKIT_CACHE_DIR": str(cache)}, timeout=600
    )
    assert result.returncode == 0, result.stderr
    return result


@pytest.fixture(scope="module")
def reference(clip, tmp_path_factory):
    """Uninterrupted analyze and reposition runs, each with its own fresh cache."""
    root = tmp_path_factory.mktemp("reference")
    run(command("analyze", clip, root / "analyze"), root / "cache-a")
    run(command("reposition", clip, root / "reposition"), root / "cache-r")
    return root


def kill_when(args: list[str], cache: Path, ready, signum: int) -> subprocess.CompletedProcess:
    """Start ``args``, send ``signum`` as soon as ``ready()`` holds, and wait for the end."""
    process = subprocess.Popen(
        args,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ | {"COMFORTKIT_CACHE_DIR": str(cache)},
    )
    deadline = time.time() + 300
    while not ready():
        assert process.poll() is None, "the run ended before reaching the stage"
        assert time.time() < deadline
        time.sleep(0.02)
    process.send_signal(signum)
    stdout, stderr = process.communicate(timeout=120)
    return subprocess.CompletedProcess(args, process.returncode, stdout, stderr)


def temporaries(*folders: Path) -> list[Path]:
    return [p for folder in folders if folder.exists() for p in folder.rglob("*.part*")]


def decoded(path: Path) -> list[np.ndarray]:
    with av.open(str(path)) as container:
        return [frame.to_ndarray(format="rgb24") for frame in container.decode(video=0)]


def assert_interrupted(result: subprocess.CompletedProcess, signum: int, out: Path, cache: Path) -> None:
    if signum == signal.SIGTERM:
        assert result.returncode == 143, result.stderr
        assert "interrupted" in result.stdout + result.stderr and "Traceback" not in result.stderr
        assert not temporaries(out, cache), "SIGTERM cleans up as Ctrl-C does"
    else:
        assert result.returncode == -signal.SIGKILL


SIGNALS = [pytest.param(signal.SIGKILL, id="kill-9"), pytest.param(signal.SIGTERM, id="sigterm")]


@pytest.mark.parametrize("signum", SIGNALS)
def test_kill_during_analysis(clip, reference, tmp_path, signum):
    out, cache = tmp_path / "o", tmp_path / "cache"
    result = kill_when(command("analyze", clip, out), cache, lambda: len(list(cache.rglob("frame_*.npz"))) >= 3, signum)
    assert_interrupted(result, signum, out, cache)
    assert not any((out / name).exists() for name in TABLES + ["summary.json"])
    run(command("analyze", clip, out), cache)
    for name in TABLES:
        assert (out / name).read_bytes() == (reference / "analyze" / name).read_bytes()
    assert not temporaries(out, cache)


@pytest.mark.parametrize("signum", SIGNALS)
def test_kill_during_the_report(clip, reference, tmp_path, signum):
    out, cache = tmp_path / "o", tmp_path / "cache"
    shutil.copytree(reference / "cache-a", cache)  # analysed already: the run goes straight to the report
    result = kill_when(command("analyze", clip, out), cache, lambda: (out / "shots.csv").exists(), signum)
    assert_interrupted(result, signum, out, cache)
    assert not (out / "summary.json").exists(), "summary.json marks a finished run"
    for name in TABLES:  # what is under a final name is complete
        assert (out / name).read_bytes() == (reference / "analyze" / name).read_bytes()
    run(command("analyze", clip, out), cache)
    assert (out / "summary.json").exists()
    for name in TABLES:
        assert (out / name).read_bytes() == (reference / "analyze" / name).read_bytes()
    assert sorted(p.name for p in (out / "report").iterdir()) == sorted(
        p.name for p in (reference / "analyze" / "report").iterdir()
    )
    assert not temporaries(out, cache)


@pytest.mark.parametrize("signum", SIGNALS)
def test_kill_during_rendering(clip, reference, tmp_path, signum):
    out, cache = tmp_path / "o", tmp_path / "cache"
    shutil.copytree(reference / "cache-r", cache)
    rendering = lambda: any(p.stat().st_size > 0 for p in out.glob(".film.sbs.*.part.mp4"))  # noqa: E731
    result = kill_when(command("reposition", clip, out), cache, rendering, signum)
    assert_interrupted(result, signum, out, cache)
    assert not (out / "film.sbs.mp4").exists() and not (out / "film.anaglyph.mp4").exists()
    if signum == signal.SIGKILL:
        assert temporaries(out), "kill -9 leaves the temporary the rerun must remove"
    run(command("reposition", clip, out), cache)
    assert not temporaries(out, cache)
    assert (out / "zdp.csv").read_bytes() == (reference / "reposition" / "zdp.csv").read_bytes()
    for name in ("film.sbs.mp4", "film.anaglyph.mp4"):
        ours, theirs = decoded(out / name), decoded(reference / "reposition" / name)
        assert len(ours) == len(theirs) == 96
        assert all(np.array_equal(a, b) for a, b in zip(ours, theirs))


@pytest.fixture(scope="module")
def many_shots(tmp_path_factory):
    """14 shots of 16 frames, 256x144 per eye: with --sheets all, 14 sheets drawn by a pool of 2 workers."""
    pairs = ("venus", "tsukuba", "teddy")
    return generate_clip(
        tmp_path_factory.mktemp("many") / "many.mp4",
        [ShotSpec(pairs[i % 3], 16, 10.0 + 4 * i) for i in range(14)],
        eye_width_px=256,
        eye_height_px=144,
    ).path


def test_sigterm_while_the_pool_draws_sheets_stops_before_the_rest(many_shots, tmp_path):
    out, cache = tmp_path / "o", tmp_path / "cache"
    args = [str(COMFORT), "analyze", str(many_shots), "-o", str(out), "--sheets", "all", "--width", "256"]
    run(args, cache)  # analysed once: the second run goes straight to the report
    assert len(list((out / "report").glob("shot_*.png"))) == 14
    shutil.rmtree(out)
    started = time.time()
    result = kill_when(args, cache, lambda: any((out / "report").glob("shot_*.png")), signal.SIGTERM)
    assert result.returncode == 128 + signal.SIGTERM, result.stderr
    assert "Traceback" not in result.stderr
    drawn = len(list((out / "report").glob("shot_*.png")))
    assert drawn < 14, f"{drawn} sheets: the pool went on drawing after SIGTERM"
    assert time.time() - started < 60
    assert not (out / "summary.json").exists() and not temporaries(out)
