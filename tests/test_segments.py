"""Segments (segments.py) give exactly the single pass: boundaries on cuts, beside cuts and mid-shot;
local process workers; reruns that redo only missing segments."""

from __future__ import annotations

import pytest

from comfortkit.io.video import open_stereo
from comfortkit.pipeline import AnalysisSettings, analyze
from comfortkit.report.tables import write_summary, write_tables
from comfortkit.segments import SegmentedDecode, plan_segments
from comfortkit.synth import ShotSpec, generate_clip

SHOTS = [
    ShotSpec("tsukuba", 16, 10.0),
    ShotSpec("venus", 6, 20.0),
    ShotSpec("teddy", 18, 14.0),
    ShotSpec("tsukuba", 16, 4.0),
]
"""Cuts at 16, 22 (a 6-frame flash: PySceneDetect's shortest-shot filter decides) and 40; 56 frames."""


@pytest.fixture(scope="module")
def intra_clip(tmp_path_factory):
    """Every frame a keyframe, so a segment may start anywhere."""
    return generate_clip(
        tmp_path_factory.mktemp("segments") / "intra.mp4",
        SHOTS,
        eye_width_px=256,
        eye_height_px=144,
        keyframe_interval=1,
    )


@pytest.fixture(scope="module")
def gop_clip(tmp_path_factory):
    """A keyframe every 8 frames, B-frames in between (decode order differs from display order)."""
    return generate_clip(
        tmp_path_factory.mktemp("segments") / "gop8.mp4",
        SHOTS,
        eye_width_px=256,
        eye_height_px=144,
        keyframe_interval=8,
    )


def settings_for(cache_root) -> AnalysisSettings:
    return AnalysisSettings(analysis_fps=4.0, matching_width_px=160, cache_root=cache_root)


def outputs(clip_path, cache_root, out_dir, decode_pass=None) -> dict[str, bytes]:
    """frames.csv, shots.csv, summary.json and the decode record of one analysis."""
    result = analyze(clip_path, settings_for(cache_root), decode_pass=decode_pass)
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
