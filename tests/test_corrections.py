"""`comfort reposition` with eye corrections: a clip with known rig, grading, order and timing errors, repositioned and
re-analysed.

Re-analysing the output with every correction on shows the errors gone (vertical <= 0.3 px,
roll <= 0.05 deg, scale <= 0.2 %, luma ratio within 0.01, eyes in order, no delay) while the
depth lands where the plan put it (p99: the exact ground truth moved by the planned shift; p1: the
plan's; 0.2 %W, as tests/test_reposition.py).
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.display import DISPLAY_PRESETS
from comfortkit.groundtruth.synth import EyeDefects, Pan, ShotSpec, _apply_defects, generate_clip, shipped_pair
from comfortkit.render.align import correction_matrix
from comfortkit.render.colour_match import apply_lut, colour_lut
from comfortkit.render.eye_corrections import EyeCorrections
from comfortkit.render.hit import shift_views
from comfortkit.repositioning.corrections import ShotCorrection
from comfortkit.repositioning.recipe import load_recipe, parse_recipe

EYE_W, EYE_H = 640, 360
PAN = Pan(horizontal_px_per_frame=1.5, vertical_px=8.0, period_frames=30.0)
GEOMETRY = EyeDefects(vertical_px=1.5, roll_deg=0.4, scale_pct=0.8)
GAINS = (0.8, 0.9, 0.75)
SHOTS = {
    "geometry": ShotSpec("venus", 16, 14.0, defects=GEOMETRY),  # every shot's range fits Sky's 3 %W
    "colour": ShotSpec("venus", 16, 10.0, defects=EyeDefects(gain_rgb=GAINS)),
    "swapped": ShotSpec("tsukuba", 16, 16.0, defects=EyeDefects(swapped=True)),
    "delay": ShotSpec("tsukuba", 48, 20.0, pan=PAN, defects=EyeDefects(delay_frames=2.0)),
}
SHOT_OF = {name: n for n, name in enumerate(SHOTS, start=1)}
TOLERANCE_PCT = 0.2


@pytest.fixture(scope="module")
def corrected(tmp_path_factory):
    """The generated clip, its repositioned output (recipe qc-fix), the plan's tables and the output's analysis."""
    import typer

    from comfortkit.cli.reposition import reposition

    folder = tmp_path_factory.mktemp("corrections")
    clip = generate_clip(
        folder / "rig.mp4",
        list(SHOTS.values()),
        eye_width_px=EYE_W,
        eye_height_px=EYE_H,
        grain_sigma=2.0,
        grain_seed=0,
        disocclusion="mirror",
    )
    cuts = folder / "cuts.txt"
    cuts.write_text("\n".join(map(str, clip.cut_frames)) + "\n")
    app = typer.Typer()
    app.command()(reposition)
    out = folder / "out"
    result = CliRunner().invoke(
        app,
        [
            str(clip.path),
            "--recipe",
            "qc-fix",
            "--out",
            str(out),
            "--cache-dir",
            str(folder / "cache"),
            "--width",
            str(EYE_W),
            "--analysis-fps",
            "4",
            "--cuts",
            str(cuts),
            "--preset",
            "veryfast",
            "--crf",
            "12",
            "--anaglyph",
            "none",
        ],
    )
    assert result.exit_code == 0, result.output + repr(result.exception)
    settings = AnalysisSettings(
        display=DISPLAY_PRESETS["tv-65"],
        budget="sky",
        analysis_fps=4.0,
        matching_width_px=EYE_W,
        cut_frames=tuple(clip.cut_frames),
        cache_root=folder / "cache",
    )
    with open(out / "report" / "zdp_shots.csv", newline="") as handle:
        shots = list(csv.DictReader(handle))
    with open(out / "zdp.csv", newline="") as handle:
        frames = list(csv.DictReader(handle))
    return clip, shots, frames, analyze(out / "rig.sbs.mp4", settings)


@pytest.mark.slow  # the corrected clip: a whole analysis, reposition and re-analysis
def test_the_plan_lists_each_correction_per_shot(corrected):
    _, shots, _, _ = corrected
    geometry, colour, swapped, delay = (shots[SHOT_OF[name] - 1] for name in SHOTS)
    assert float(geometry["correct_vertical_px"]) == pytest.approx(1.5, abs=0.3)
    assert float(geometry["correct_roll_deg"]) == pytest.approx(0.4, abs=0.1)
    assert float(geometry["correct_scale_pct"]) == pytest.approx(0.8, abs=0.3)
    for channel, gain in zip("rgb", GAINS):
        assert float(colour[f"colour_gain_{channel}"]) == pytest.approx(1 / gain, rel=0.05)
    assert swapped["swapped"] == "True" and geometry["swapped"] == "False"
    assert delay["delay_frames"] == "2" and delay["repeated_frames"] == "2" and geometry["delay_frames"] == "0"
    assert float(delay["correct_vertical_px"]) == 0 and "vertical not corrected" in delay["correction_notes"]


@pytest.mark.slow  # the corrected clip
def test_reanalysis_shows_the_errors_corrected(corrected):
    _, _, _, after = corrected
    qc = {name: after.qc_shots[SHOT_OF[name] - 1] for name in SHOTS}
    for name, shot in qc.items():
        assert abs(shot.vertical_px) <= 0.3 and abs(shot.roll_deg) <= 0.05 and abs(shot.scale_pct) <= 0.2, (name, shot)
        assert abs(shot.luma_ratio - 1.0) <= 0.01, (name, shot.luma_ratio)
        assert shot.eyes_swapped is False, name
    assert qc["delay"].eye_delay_frames == pytest.approx(0.0, abs=0.25), qc["delay"]


@pytest.mark.slow  # the corrected clip
def test_the_depth_lands_where_the_plan_put_it(corrected):
    clip, shots, frames, after = corrected
    limits = load_recipe("qc-fix").limits
    truth = {t.frame: t for t in clip.truth}
    inside = {int(r["shot"]) for r in shots if r["status_after"] == "inside"}
    assert {SHOT_OF["colour"], SHOT_OF["swapped"]} <= inside
    checked = 0
    for i, frame in enumerate(after.frames.frame):
        t = truth[int(frame)]
        if t.shot not in inside:
            continue
        checked += 1
        p1, p99 = after.frames.disp_p1_pct[i], after.frames.disp_p99_pct[i]
        assert p99 <= limits.front_max_pct + TOLERANCE_PCT and p1 >= -limits.behind_max_pct - TOLERANCE_PCT, (
            t.shot,
            p1,
            p99,
        )
        shift_pct = float(frames[int(frame)]["zdp_shift_pct"])
        assert p99 == pytest.approx(t.disp_p99_pct - shift_pct, abs=TOLERANCE_PCT), t.shot
        assert p1 == pytest.approx(float(frames[int(frame)]["disp_p1_pct_after"]), abs=TOLERANCE_PCT), (
            t.shot
        )  # as test_reposition
    assert checked >= 5  # about 3 analysed frames in each of the two shots


def test_one_warp_undoes_a_known_rig_error_with_the_shift():
    left = shipped_pair("venus").left
    height, width = left.shape[:2]
    defects = EyeDefects(vertical_px=2.0, roll_deg=0.5, scale_pct=1.0)
    right = _apply_defects(left, defects)
    correction = correction_matrix(defects.vertical_px, defects.roll_deg, defects.scale_pct, width, height)
    _, aligned = shift_views(left, right, 0.0, width, height, right_correction=correction)
    _, shifted = shift_views(left, right, 6.0, width, height, right_correction=correction)  # +3 px for the right eye
    inner = (slice(20, height - 20), slice(20, width - 20))
    error = lambda a, b: np.abs(a.astype(np.float64) - b.astype(np.float64))[inner].mean()  # noqa: E731
    assert error(aligned, left) < 0.25 * error(right, left) and error(aligned, left) < 2.5
    assert error(shifted[:, 3:], left[:, :-3]) == pytest.approx(error(aligned, left), abs=0.5)


def test_the_colour_table_undoes_a_gain_in_linear_light():
    left = shipped_pair("teddy").left
    darker = _apply_defects(left, EyeDefects(gain_rgb=GAINS))
    matched = apply_lut(darker, colour_lut(tuple(1 / g for g in GAINS), (0.0, 0.0, 0.0)))
    usable = (left > 20) & (left < 200)  # not clipped or quantised to nothing by the gain
    assert (
        np.abs(matched.astype(int) - left.astype(int))[usable].mean()
        < 1.0
        < np.abs(darker.astype(int) - left.astype(int))[usable].mean()
    )


def test_the_early_eye_is_delayed_by_whole_frames_and_the_first_frame_repeats():
    plan = [ShotCorrection(1, 0, 5, delay_frames=2), ShotCorrection(2, 6, 9, delay_frames=-1, swapped=True)]
    eyes = EyeCorrections(plan, 4, 2)
    frame = lambda i, eye: np.full((2, 4, 3), 10 * i + eye, np.uint8)  # noqa: E731
    shown = [tuple(int(v[0, 0, 0]) for v in eyes.views(i, frame(i, 0), frame(i, 1))) for i in range(10)]
    assert [left for left, _ in shown[:6]] == [0, 0, 0, 10, 20, 30]  # left delayed by 2, frame 0 repeated twice
    assert [right for _, right in shown[:6]] == [1, 11, 21, 31, 41, 51]
    assert shown[6:] == [(61, 60), (71, 60), (81, 70), (91, 80)]  # swapped, then the right eye delayed by 1
    assert plan[0].repeated_frames == 2 and eyes.right_correction(3) is None


def test_correction_keys_are_validated_and_off_by_default():
    from comfortkit.errors import UserError
    from comfortkit.repositioning.corrections import enabled_corrections

    assert enabled_corrections(load_recipe("tv-sky")) == ()
    assert enabled_corrections(load_recipe("qc-fix")) == ("vertical", "roll", "scale", "colour", "swap", "delay")
    with pytest.raises(UserError, match="correct.roll"):
        parse_recipe("[correct]\nroll = 1\n", "bad", "test")
    assert math.isfinite(load_recipe("qc-fix").limits.front_max_pct)
