"""Shared fixtures (clips with exact ground truth, rendered once per test session) and the one way the tests run
the ``comfort`` command and judge its refusals."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from comfortkit.groundtruth.synth import ShotSpec, generate_clip

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
"""The shared test data: ../shared/data beside the clone (read-only)."""


def shared_data(*parts: str) -> Path:
    """A path under SHARED_DATA; the calling test is skipped, always with this one reason, when it is missing."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"needs the shared test data ../shared/data beside the clone ({path} is missing)")
    return path


COMFORT = Path(sys.executable).with_name("comfort")
"""The installed entry point, beside the interpreter running the tests (the venv's bin/)."""
DECODING = "decoding frames"
"""What the progress bar says while frames are decoded: absent from a refusal made before decoding."""


def comfort(*args: object, cache: Path, cwd: Path | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    """``comfort ARGS`` through the installed entry point, with a private cache and wide lines (no wrapping inside a
    sentence)."""
    env = os.environ | {"COMFORTKIT_CACHE_DIR": str(cache), "COLUMNS": "400"}
    return subprocess.run(
        [str(COMFORT), *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd, timeout=timeout
    )


def assert_one_sentence(result: subprocess.CompletedProcess, *words: str, before_decoding: bool = False) -> str:
    """Exit 2, and stderr ends with 'error: <one sentence>' naming every one of ``words``, with no traceback (and,
    ``before_decoding``, no frame decoded first); the sentence is returned."""
    assert result.returncode == 2, (result.returncode, result.stderr)
    text = " ".join(result.stderr.split())
    assert text.count("error: ") == 1, text
    assert "internal error" not in text and "Traceback" not in text, text
    assert not before_decoding or DECODING not in text, f"refused only after decoding started: {text}"
    text = text[text.index("error: ") :]  # after any progress lines: the error is the last thing said
    assert text.endswith("."), text
    assert not re.search(r"[.!?] [A-Z]", text[len("error: ") :]), f"more than one sentence: {text}"
    for word in words:
        assert word in text, (word, text)
    return text


GROUND_TRUTH_SHOTS = [
    ShotSpec("tsukuba", 30, 22.0, 22.0),  # mostly behind, a little in front
    ShotSpec("venus", 30, 40.0, 25.0),  # drifting forward, behind the screen
    ShotSpec("teddy", 30, 30.0, 30.0),  # deep range (6.2 %W), mostly in front
]
"""Three shots with cuts at frames 30 and 60, Δ in px at the 960-px eye width."""


@pytest.fixture(scope="session")
def ground_truth_clip(tmp_path_factory):
    return generate_clip(
        tmp_path_factory.mktemp("clips") / "truth_hsbs.mp4", GROUND_TRUTH_SHOTS, eye_width_px=960, eye_height_px=540
    )


@pytest.fixture(scope="session")
def tiny_clip(tmp_path_factory):
    """A 24-frame 320x180-per-eye half-SBS clip (two shots, cut at frame 12): quick to analyse."""
    return generate_clip(
        tmp_path_factory.mktemp("tiny") / "tiny_hsbs.mp4",
        [ShotSpec("tsukuba", 12, 10.0), ShotSpec("venus", 12, 20.0)],
        eye_width_px=320,
        eye_height_px=180,
    )


@pytest.fixture(scope="session")
def congo_tb() -> Path:
    """Real top-bottom 360 stereo footage with Stereo3D metadata (1920x1080 stored, 300 frames)."""
    return shared_data("video", "gvr_congo_TB360.mp4")


@pytest.fixture(scope="session")
def mvhevc_spatial() -> Path:
    """A genuine two-layer MV-HEVC spatial video (160x120 per eye); left eye R = 200, right eye R = 80 (NOTES.txt)."""
    return shared_data("video", "mvhevc_spatial_160x120.mp4")


@pytest.fixture()
def cache_dir(tmp_path) -> Path:
    return tmp_path / "cache"
