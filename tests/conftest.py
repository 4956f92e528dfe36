"""Shared fixtures: clips with exact ground truth, rendered once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

from comfortkit.synth import ShotSpec, generate_clip

SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
CONGO_TB = SHARED_DATA / "video" / "gvr_congo_TB360.mp4"

GROUND_TRUTH_SHOTS = [
    ShotSpec("tsukuba", 30, 22.0, 22.0),   # mostly behind, a little in front
    ShotSpec("venus", 30, 40.0, 25.0),     # drifting forward, behind the screen
    ShotSpec("teddy", 30, 30.0, 30.0),     # deep range (6.2 %W), mostly in front
]
"""Three shots with cuts at frames 30 and 60, Δ in px at the 960-px eye width."""


@pytest.fixture(scope="session")
def ground_truth_clip(tmp_path_factory):
    return generate_clip(tmp_path_factory.mktemp("clips") / "truth_hsbs.mp4", GROUND_TRUTH_SHOTS, eye_width_px=960, eye_height_px=540)


@pytest.fixture()
def cache_dir(tmp_path) -> Path:
    return tmp_path / "cache"
