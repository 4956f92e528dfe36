"""`analyze` against exact ground truth: cuts, per-frame p1/p99 and behind share on generated clips."""

from __future__ import annotations

import numpy as np
import pytest

from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.groundtruth.synth import ShotSpec, generate_clip


@pytest.fixture(scope="module")
def analysis(ground_truth_clip, tmp_path_factory):
    settings = AnalysisSettings(analysis_fps=8.0, cache_root=tmp_path_factory.mktemp("cache"))
    return analyze(ground_truth_clip.path, settings)


def test_cuts_are_found_within_one_frame(analysis, ground_truth_clip):
    found = [shot.start_frame for shot in analysis.shots[1:]]
    assert len(found) == len(ground_truth_clip.cut_frames)
    for got, expected in zip(found, ground_truth_clip.cut_frames):
        assert abs(got - expected) <= 1


def _truth_and_measured(analysis, clip, column):
    truth = {t.frame: getattr(t, column) for t in clip.truth}
    measured = getattr(analysis.frames, column)
    return np.array([truth[int(f)] for f in analysis.frames.frame]), measured


@pytest.mark.parametrize("column", ["disp_p1_pct", "disp_p99_pct"])
def test_robust_extremes_match_ground_truth_within_0_1_pct(analysis, ground_truth_clip, column):
    truth, measured = _truth_and_measured(analysis, ground_truth_clip, column)
    for shot in (1, 2, 3):
        in_shot = analysis.frames.shot == shot
        error = np.median(np.abs(measured[in_shot] - truth[in_shot]))
        assert error <= 0.1, f"shot {shot}: median |{column} error| {error:.3f} %W"


def test_behind_share_within_three_points(analysis, ground_truth_clip):
    truth, measured = _truth_and_measured(analysis, ground_truth_clip, "behind_share")
    assert np.median(np.abs(measured - truth)) <= 0.03


def test_drift_within_a_shot_is_followed(analysis, ground_truth_clip):
    """Shot 2 moves forward by 15 px (1.56 %W) over its frames: the measured median must too."""
    truth, measured = _truth_and_measured(analysis, ground_truth_clip, "disp_p50_pct")
    in_shot = analysis.frames.shot == 2
    assert truth[in_shot][-1] - truth[in_shot][0] > 1.2
    np.testing.assert_allclose(measured[in_shot], truth[in_shot], atol=0.15)


def test_layout_detected_as_half_side_by_side(analysis):
    assert analysis.source.layout.name == "hsbs"
    assert analysis.source.eye_width_px == 960


def test_window_violations_are_flagged_where_the_truth_has_them(analysis, ground_truth_clip):
    """A shot is flagged at an edge exactly when more than 5 % of that edge band is truly in front."""
    for shot in analysis.shots:
        truth = [t for t in ground_truth_clip.truth if t.shot == shot.shot]
        for side in ("left", "right"):
            truly = max(getattr(t, f"window_{side}_share") for t in truth) > 0.05
            flagged = any(f"window violation at the {side}" in r for r in shot.reasons)
            assert flagged == truly, f"shot {shot.shot} {side} edge"


def test_no_shot_of_the_ground_truth_clip_reaches_the_search_range(analysis):
    assert not any("search range" in r for shot in analysis.shots for r in shot.reasons)
    assert analysis.frames.range_edge_share.max() < 0.01


def test_content_beyond_the_search_range_is_reported(tmp_path):
    """Teddy at Δ = 0 reaches p99 ≈ 9.6 %W in front: past the 8 %W that the sky budget's range covers."""
    clip = generate_clip(tmp_path / "deep.mp4", [ShotSpec("teddy", 6, 0.0)], eye_width_px=640, eye_height_px=360)
    assert max(t.disp_p99_pct for t in clip.truth) > 9.0
    result = analyze(clip.path, AnalysisSettings(analysis_fps=24.0, cache_root=tmp_path / "cache"))
    assert result.search_range_px.max_px == pytest.approx(
        0.08 * result.settings.matching_width_px
    )  # 8 %W at the matching width
    assert result.frames.disp_p99_pct.max() < 8.05, "the matcher cannot see past its range..."
    assert result.frames.range_edge_share.max() > 0.01, "...so the pile-up at its edge is measured"
    assert any("search range" in r for r in result.shots[0].reasons)
