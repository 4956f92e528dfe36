"""The ZDPShift bench: metrics on hand-computed cases, Δ scaling, masks, outputs and the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from comfortkit.cli.bench import bench
from comfortkit.groundtruth.zdpshift import (
    buildable_matchers,
    builtin_pair,
    deltas_at_width,
    generated_clip,
    markdown,
    plot_epe,
    run_bench,
    score,
    scored_mask,
    temporal_epe,
    write_json,
)
from comfortkit.matchers import DEFAULT_MATCHER, names


def test_score_matches_hand_computed_errors():
    gt = np.array([[2.0, -1.0, 0.0, 5.0]], np.float32)
    px = np.array([[2.5, 1.0, -0.6, 1.0]], np.float32)  # errors 0.5, 2, 0.6, 4
    valid = np.array([[True, True, False, True]])
    metrics = score(px, valid, gt, np.ones_like(valid))
    assert metrics["epe_px"] == pytest.approx((0.5 + 2 + 0.6 + 4) / 4)
    assert metrics["bad1_pct"] == pytest.approx(50.0) and metrics["bad3_pct"] == pytest.approx(25.0)
    assert metrics["behind_true_pct"] == pytest.approx(25.0)  # only -1 is < -0.5 px
    assert metrics["behind_error_pct"] == pytest.approx(0.0)  # predicted: only -0.6 is behind, same share
    assert metrics["invalid_pct"] == pytest.approx(25.0)
    assert metrics["epe_valid_px"] == pytest.approx((0.5 + 2 + 4) / 3)


def test_score_counts_only_scored_pixels():
    gt = np.array([[1.0, 1.0]], np.float32)
    metrics = score(np.array([[1.0, 101.0]], np.float32), np.ones((1, 2), bool), gt, np.array([[True, False]]))
    assert metrics["epe_px"] == 0.0 and metrics["scored_pct"] == 50.0


def test_scored_mask_drops_unknown_occluded_and_out_of_frame_pixels():
    gt = np.array([[3.0, np.nan, 1.0, 1.0, -2.0, -1.0]], np.float32)
    nonoccluded = np.array([[True, True, True, False, True, True]])
    # x - d: -3 (outside), nan, 1, 2 (occluded), 6 (outside a 6-px view), 6 (outside)
    np.testing.assert_array_equal(scored_mask(gt, nonoccluded)[0], [False, False, True, False, False, False])


def test_temporal_epe_counts_only_change_the_truth_does_not_have():
    truths = [np.zeros((1, 3), np.float32), np.full((1, 3), -2.0, np.float32), np.full((1, 3), -4.0, np.float32)]
    offset = [np.float32(0.5), np.float32(0.5), np.float32(1.0)]  # a constant bias is not flicker, a jump is
    predictions = [t + o for t, o in zip(truths, offset)]
    scored = [np.ones((1, 3), bool)] * 3
    assert temporal_epe(predictions, truths, scored) == pytest.approx((0.0 + 0.5) / 2)


def test_generated_clip_is_exact_and_drifts_across_the_screen():
    clip = generated_clip(builtin_pair("venus"), 4, 320)
    assert len(clip) == 4
    first, last = clip[0].disparity_px, clip[-1].disparity_px
    np.testing.assert_allclose(first - last, (32 + 16) / 3, rtol=1e-5)  # Δ from -16 to +32 px at 960
    assert (last < 0).mean() > 0.5 and (first > 0).all()


def test_deltas_scale_with_width_and_stay_whole_pixels():
    assert deltas_at_width((-16, 0, 16, 24, 32), 960) == [-16, 0, 16, 24, 32]
    assert deltas_at_width((-16, 0, 16, 24, 32), 480) == [-8, 0, 8, 12, 16]
    assert deltas_at_width((-16, 0, 16, 24, 32), 320) == [-5, 0, 5, 8, 11]


@pytest.fixture(scope="module")
def small_report():
    return run_bench([builtin_pair("venus")], ["c2f", "onesided"], width_px=320, clip_frames=4)


def test_bench_shows_signed_flat_and_one_sided_collapsing(small_report):
    epe = {m: [small_report.find(m, "venus", d).epe_px for d in small_report.deltas_px] for m in ("c2f", "onesided")}
    assert max(epe["c2f"]) - min(epe["c2f"]) < 0.05 and max(epe["c2f"]) < 0.35
    assert epe["onesided"][-1] > 10 * epe["onesided"][1]  # Δ = +11 (+32 at 960) vs Δ = 0
    assert all(r.seconds > 0 for r in small_report.results)
    tepe = {t.matcher: t.tepe_px for t in small_report.temporal}
    assert tepe["c2f"] < 0.3 < tepe["onesided"]  # the one-sided reference jumps as the scene crosses the screen


def test_outputs_table_plot_and_json(small_report, tmp_path):
    table = markdown(small_report)
    assert "| c2f | venus |" in table and "EPE Δ=+11 (px)" in table
    plot_epe(small_report, tmp_path / "epe.png")
    image = cv2.imread(str(tmp_path / "epe.png"))
    assert image is not None and image.shape[1] > 200
    write_json(small_report, tmp_path / "bench.json")
    payload = json.loads((tmp_path / "bench.json").read_text())
    assert payload["default_matcher"] == DEFAULT_MATCHER
    first = payload["results"][0]
    assert {"matcher", "pair", "delta_px", "epe_px", "bad3_pct", "seconds"} <= set(first)
    assert len(payload["results"]) == 2 * 5
    assert "TEPE (px)" in table and {t["matcher"] for t in payload["temporal"]} == {"c2f", "onesided"}
    assert not list(tmp_path.glob(".*part*"))  # no temporary file left behind


def _app() -> typer.Typer:
    app = typer.Typer()
    app.command("bench")(bench)
    app.command("other")(lambda: None)  # two commands, so `bench` is addressed by name as under `comfort`
    return app


def test_cli_runs_a_pair_given_by_paths_and_writes_its_outputs(tmp_path):
    venus = Path(__file__).resolve().parents[1] / "comfortkit" / "data" / "pairs" / "venus"
    result = CliRunner().invoke(
        _app(),
        [
            "bench",
            "--pair",
            f"{venus / 'left.png'},{venus / 'right.png'},{venus / 'disp_left_x8.pgm'}",
            "--gt-scale",
            "8",
            "--matcher",
            "c2f",
            "--width-px",
            "240",
            "--deltas-px",
            "0,32",
            "--json",
            str(tmp_path / "r.json"),
            "--out",
            str(tmp_path / "out"),
        ],
    )
    assert result.exit_code == 0, result.output
    results = json.loads((tmp_path / "r.json").read_text())["results"]
    assert [(r["matcher"], r["pair"], r["delta_px"]) for r in results] == [("c2f", "venus", 0), ("c2f", "venus", 8)]
    assert (tmp_path / "out" / "bench.md").exists() and (tmp_path / "out" / "bench.png").exists()


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["--pair", "a.png,b.png"], "LEFT,RIGHT,GT"),
        (["--matcher", "nope"], "Unknown matcher"),
        (["--builtin", "nope"], "Unknown built-in pair"),
        (["--deltas-px", "1,x"], "--deltas-px"),
    ],
)
def test_cli_rejects_bad_input_in_one_sentence(arguments, message):
    result = CliRunner().invoke(_app(), ["bench", *arguments])
    assert result.exit_code == 2
    assert message in result.output


def test_all_matchers_by_default_skips_those_needing_user_options():
    built, skipped = buildable_matchers()
    assert DEFAULT_MATCHER in built and sorted(built + list(skipped)) == sorted(names())
    assert "raft" in skipped and "weights" in skipped["raft"]


def test_cli_passes_matcher_options_and_rejects_malformed_ones():
    result = CliRunner().invoke(
        _app(),
        [
            "bench",
            "--builtin",
            "venus",
            "--matcher",
            "c2f",
            "--width-px",
            "160",
            "--deltas-px",
            "0",
            "--option",
            "c2f.margin_px=8",
        ],
    )
    assert result.exit_code == 0, result.output
    result = CliRunner().invoke(_app(), ["bench", "--builtin", "venus", "--matcher", "c2f", "--option", "c2f.nope=1"])
    assert result.exit_code == 2 and "does not take the options nope" in result.output
    result = CliRunner().invoke(_app(), ["bench", "--option", "margin"])
    assert result.exit_code == 2 and "NAME.KEY=VALUE" in result.output
