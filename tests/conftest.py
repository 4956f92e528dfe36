"""Shared fixtures: clips with exact ground truth, rendered once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

from comfortkit.synth import ShotSpec, generate_clip

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
"""The shared test data: ../shared/data beside the clone (read-only)."""


def shared_data(*parts: str) -> Path:
    """A path under SHARED_DATA; the calling test is skipped, always with this one reason, when it is missing."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"needs the shared test data ../shared/data beside the clone ({path} is missing)")
    return path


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
