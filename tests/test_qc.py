"""Between-the-eyes QC on generated clips with exactly known defects (real left views, known depth)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from conftest import assert_one_sentence, comfort

from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.groundtruth.synth import EyeDefects, Grade, Pan, ShotSpec, generate_clip
from comfortkit.io.pairs import StereoPair
from comfortkit.qc.limits import QCLimits

EYE_W, EYE_H = 640, 360
PAN = Pan(horizontal_px_per_frame=1.5, vertical_px=8.0, period_frames=30.0)
SHOTS = {
    "clean": ShotSpec("tsukuba", 60, 26.0, pan=PAN, grade=Grade()),  # all behind the screen, inside the budget
    "geometry": ShotSpec(
        "venus", 24, 26.0, defects=EyeDefects(vertical_px=1.5, roll_deg=0.4, scale_pct=0.8, keystone_px=1.0)
    ),
    "luma": ShotSpec("teddy", 24, 26.0, defects=EyeDefects(gain_rgb=(0.8, 0.8, 0.8))),
    "delay": ShotSpec("tsukuba", 60, 14.0, pan=PAN, defects=EyeDefects(delay_frames=1.5)),
    "swapped": ShotSpec("teddy", 24, 26.0, defects=EyeDefects(swapped=True)),
    "frozen": ShotSpec("venus", 36, 26.0, pan=PAN, defects=EyeDefects(not_3d="frozen")),
    "identical": ShotSpec("tsukuba", 24, 14.0, defects=EyeDefects(not_3d="identical")),
    "blur": ShotSpec("venus", 24, 26.0, defects=EyeDefects(blur_sigma_px=1.5)),
    "black": ShotSpec("teddy", 16, 26.0, defects=EyeDefects(not_3d="black")),
}
SHOT_OF = {name: n for n, name in enumerate(SHOTS, start=1)}


@pytest.fixture(scope="module")
def qc_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("qc")
    clip = generate_clip(
        folder / "defects_hsbs.mp4",
        list(SHOTS.values()),
        eye_width_px=EYE_W,
        eye_height_px=EYE_H,
        grain_sigma=2.0,
        grain_seed=0,
        disocclusion="mirror",
    )
    settings = AnalysisSettings(
        budget="divergence",
        analysis_fps=4.0,
        matching_width_px=EYE_W,
        cut_frames=tuple(clip.cut_frames),
        cache_root=folder / "cache",
    )
    return clip, analyze(clip.path, settings)


def _qc_alarms(score) -> list[str]:
    """The shot's warn/fail reasons that come from the QC, not from the depth budget."""
    depth = ("%W", "window violation", "search range")
    return [r for r in score.reasons if not any(p in r for p in depth)]


def _shot(result, name: str):
    return result.qc_shots[SHOT_OF[name] - 1], result.shots[SHOT_OF[name] - 1]


def test_geometry_is_recovered(qc_run):
    _, result = qc_run
    qc, score = _shot(result, "geometry")
    assert qc.vertical_px == pytest.approx(1.5, abs=0.3)
    assert qc.roll_deg == pytest.approx(0.4, abs=0.1)
    assert qc.scale_pct == pytest.approx(0.8, abs=0.3)
    assert qc.keystone == pytest.approx(1.0, abs=0.5)
    assert _qc_alarms(score) == [], "all within BT.2293's detection limits"


def test_luma_ratio_blur_and_delay_are_recovered(qc_run):
    _, result = qc_run
    assert _shot(result, "luma")[0].luma_ratio == pytest.approx(0.8, abs=0.02)
    assert any("luma ratio 0.8" in r and "limit 0.10" in r for r in _shot(result, "luma")[1].reasons)
    assert _shot(result, "blur")[0].sharpness_ratio < 0.6 < _shot(result, "geometry")[0].sharpness_ratio
    delay, score = _shot(result, "delay")
    assert delay.eye_delay_frames == pytest.approx(1.5, abs=0.25)
    assert score.verdict == "fail" and any(
        r.startswith("fail: eye delay +1.") and "right eye late" in r for r in score.reasons
    )


def test_a_soft_right_eye_fails_the_sharpness_limit_and_a_clean_one_passes(qc_run):
    from comfortkit.qc.verdicts import qc_reasons
    from comfortkit.repositioning.recipe import parse_recipe

    _, result = qc_run
    blur, score = _shot(result, "blur")  # Gaussian blur, sigma 1.5 px, on the right eye only
    limit = QCLimits().sharpness_ratio_tolerance
    assert score.verdict == "fail" and any(
        r.startswith("fail: sharpness ratio 0.") and "right eye softer" in r and f"limit {limit:.2f}" in r
        for r in score.reasons
    )
    assert "OTHER" in csv_row(qc_run, "blur")["qc_terms"]
    for name in ("clean", "geometry", "luma", "delay"):  # sharp eyes, whatever else is wrong with them
        assert not any("sharpness" in r for r in _shot(result, name)[1].reasons), name
    loose = QCLimits().overridden({"sharpness_ratio_tolerance": 0.95})
    assert not any("sharpness" in r for r in qc_reasons(blur, loose, EYE_H)[0])
    recipe_limits = parse_recipe("[budget]\nsharpness_ratio_tolerance = 0.95\n", "qc", "test").qc_limits
    assert recipe_limits == loose


def test_swapped_and_not_3d_shots_are_found(qc_run):
    _, result = qc_run
    swapped, score = _shot(result, "swapped")
    assert swapped.eyes_swapped is True and swapped.eyes_swapped_confidence > 0.2
    assert score.verdict == "fail" and "SWAPPED-EYES" in csv_row(qc_run, "swapped")["qc_terms"]
    for name in ("frozen", "identical", "black"):
        qc, score = _shot(result, name)
        assert qc.not_3d_share > 0.8, name
        assert score.verdict == "fail" and any(r.startswith("fail: not 3-D") for r in score.reasons)


def test_no_false_alarm_on_a_clean_pan_with_grain_and_a_grade(qc_run):
    _, result = qc_run
    qc, score = _shot(result, "clean")
    assert abs(qc.vertical_px) < 0.3 and abs(qc.roll_deg) < 0.1 and abs(qc.scale_pct) < 0.3
    assert abs(qc.luma_ratio - 1) < 0.02 and qc.eyes_swapped is False and qc.not_3d_share == 0
    assert abs(qc.eye_delay_frames) < 0.25
    assert _qc_alarms(score) == [], "no QC alarm of any kind (the depth budget's own reasons aside)"
    for name in SHOTS:
        if name not in ("swapped",):
            assert _shot(result, name)[0].eyes_swapped is not True, name
        if name not in ("frozen", "identical", "black"):
            assert _shot(result, name)[0].not_3d_share == 0, name


def csv_row(qc_run, name: str) -> dict:
    from comfortkit.report.tables import shots_csv

    _, result = qc_run
    rows = list(csv.DictReader(shots_csv(result).splitlines()))
    return rows[SHOT_OF[name] - 1]


def test_columns_and_limits_reach_the_tables(qc_run, tmp_path):
    from comfortkit.report.tables import frames_csv

    _, result = qc_run
    frames = list(csv.DictReader(frames_csv(result).splitlines()))
    for column in (
        "vertical_px",
        "vertical_p95_px",
        "roll_deg",
        "scale_pct",
        "keystone",
        "luma_ratio",
        "colour_delta_e2000",
        "sharpness_ratio",
    ):
        assert column in frames[0]
    row = csv_row(qc_run, "delay")
    assert float(row["eye_delay_frames"]) == pytest.approx(1.5, abs=0.25) and "OTHER" in row["qc_terms"]
    assert 0 < float(row["eye_delay_se_frames"]) < 0.1
    for column in ("eyes_swapped", "eyes_swapped_confidence", "not_3d_share", "vertical_se_px", "feature_matches"):
        assert column in row
    for name in SHOTS:  # what changes no verdict is a note, never a reason
        shot = csv_row(qc_run, name)
        assert "not measured" not in shot["reasons"], name
    assert "not measured: eye delay" in csv_row(qc_run, "geometry")["notes"], "a still shot has no delay to measure"
    # a tighter roll limit turns the geometry shot's 0.4 deg into a failure
    judged = analyze(
        result.source.info.path,
        AnalysisSettings(
            budget="divergence",
            analysis_fps=4.0,
            matching_width_px=EYE_W,
            cut_frames=result.settings.cut_frames,
            cache_root=result.settings.cache_root,
            qc_limits=QCLimits().overridden(["roll_max_deg=0.15"]),
        ),
    )
    assert any(
        r.startswith("fail: roll +0.4") and "0.15 deg" in r for r in judged.shots[SHOT_OF["geometry"] - 1].reasons
    )


def test_a_shot_without_features_is_not_measured(tmp_path):
    flat = np.full((270, 480, 3), 128, np.uint8)
    pair = StereoPair("flat", flat, flat, np.full((270, 480), 5.0, np.float32))
    clip = generate_clip(
        tmp_path / "flat.mp4", [ShotSpec("flat", 12, 0.0)], eye_width_px=480, eye_height_px=270, pairs={"flat": pair}
    )
    result = analyze(
        clip.path,
        AnalysisSettings(analysis_fps=6.0, matching_width_px=480, cache_root=tmp_path / "cache", layout="hsbs"),
    )
    qc, score = result.qc_shots[0], result.shots[0]
    assert math.isnan(qc.vertical_px) and math.isnan(qc.roll_deg)
    assert any(r.startswith("not measured: geometry") and "too few feature matches" in r for r in score.notes)
    assert any(r.startswith("not measured: eye order") for r in score.notes)
    assert not any("not measured" in r for r in score.reasons), "notes are not reasons"


def test_no_qc_switches_it_off(qc_run, tmp_path):
    clip, _ = qc_run
    result = analyze(
        clip.path, AnalysisSettings(analysis_fps=1.0, matching_width_px=320, cache_root=tmp_path / "cache", qc=False)
    )
    assert result.qc_shots == [] and not any("not 3-D" in r or "roll" in r for s in result.shots for r in s.reasons)


def test_limits_come_from_recipes_and_the_command_line(tmp_path):

    from comfortkit.errors import UserError
    from comfortkit.repositioning.recipe import parse_recipe

    recipe = parse_recipe("[budget]\nroll_max_deg = 0.2\nvertical_max_px = 4\n", "qc", "test")
    assert recipe.qc_limits.roll_max_deg == 0.2 and recipe.qc_limits.vertical_limit_px(540) == pytest.approx(2.0)
    with pytest.raises(UserError, match="budget.scale_max_pct"):
        parse_recipe("[budget]\nscale_max_pct = -1\n", "qc", "test")
    result = comfort("analyze", "--sample", "-o", tmp_path / "out", "--qc-limit", "roll=1", cache=tmp_path / "cache")
    assert_one_sentence(result, "Unknown QC limit 'roll'")
    assert not (tmp_path / "out" / "shots.csv").exists()


def test_a_smooth_picture_with_depth_is_3d_though_its_eyes_differ_by_less_than_a_level(tmp_path):
    """A sky gradient with faint clouds 10 px behind the screen: the blurred eye views differ by under a level (the
    'identical' threshold), but the matcher measures its depth, so no frame is taken for 2-D."""
    import cv2

    from comfortkit.io.open import open_stereo
    from comfortkit.io.video import DecodeLog
    from comfortkit.qc.motion import EyeSignals, eye_lumas
    from comfortkit.qc.not_3d import IDENTICAL_LEVELS

    height, width = 540, 960
    rows = np.mgrid[0:height, 0:width][0].astype(np.float32) / height
    clouds = cv2.GaussianBlur(np.random.default_rng(1).normal(0, 1, (height, width)).astype(np.float32), (0, 0), 12)
    sky = np.stack([150 + 60 * rows, 180 + 40 * rows, 235 + 10 * rows], -1) + 3 * (clouds / clouds.std())[..., None]
    pair = StereoPair("sky", np.clip(sky, 0, 255).astype(np.uint8), None, np.full((height, width), -10.0, np.float32))
    clip = generate_clip(
        tmp_path / "sky.mp4",
        [ShotSpec("sky", 12, 0.0)],
        EYE_W,
        EYE_H,
        pairs={"sky": pair},
        grain_sigma=1.0,
        grain_seed=0,
    )
    source = open_stereo(clip.path, layout="hsbs")
    signals = EyeSignals(source.eye_width_px, source.eye_height_px)
    for decoded in source.frames(DecodeLog()):
        signals.feed(decoded.index, *eye_lumas(source, decoded))
    assert np.median(signals.values["eye_difference"]) < IDENTICAL_LEVELS, "the case this test is about"
    result = analyze(clip.path, AnalysisSettings(analysis_fps=6.0, cache_root=tmp_path / "cache", layout="hsbs"))
    assert result.shots[0].disp_p50_pct == pytest.approx(-10.0 * EYE_W / 960 * 100 / EYE_W, abs=0.2), "depth measured"
    assert result.qc_shots[0].not_3d_share == 0
    assert not any("not 3-D" in r for r in result.shots[0].reasons)
