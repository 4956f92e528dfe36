"""`comfort analyze` as a user runs it: outputs, cache reuse, interruption, bad input."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import assert_one_sentence, comfort

from comfortkit.comfort import BUDGET_RULES
from comfortkit.display import DISPLAY_PRESETS
from comfortkit.groundtruth.synth import ShotSpec, generate_clip
from comfortkit.matchers import MATCHERS

FRAME_COLUMNS = [
    "frame",
    "time_s",
    "timecode",
    "shot",
    "disp_p1_pct",
    "disp_p5_pct",
    "disp_p50_pct",
    "disp_p95_pct",
    "disp_p99_pct",
    "behind_share",
    "valid_share",
    "angle_p1_deg",
    "angle_p99_deg",
]
"""The first columns of frames.csv, in the README's order."""
SHOT_COLUMNS = [
    "shot",
    "start_frame",
    "end_frame",
    "start_s",
    "end_s",
    "disp_p1_pct",
    "disp_p50_pct",
    "disp_p99_pct",
    "behind_share",
    "jump_pct",
    "verdict",
    "reasons",
]


def rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def two_shot_clip(tmp_path_factory):
    return generate_clip(
        tmp_path_factory.mktemp("cli") / "two_shots.mp4",
        [ShotSpec("venus", 24, 30.0), ShotSpec("tsukuba", 24, 10.0)],
        eye_width_px=640,
        eye_height_px=360,
    )


def test_outputs_follow_the_contract(two_shot_clip, tmp_path, cache_dir):
    out = tmp_path / "out"
    result = comfort("analyze", str(two_shot_clip.path), "-o", str(out), "--analysis-fps", "4", cache=cache_dir)
    assert result.returncode == 0, result.stderr
    frames = rows(out / "frames.csv")
    assert list(frames[0])[: len(FRAME_COLUMNS)] == FRAME_COLUMNS
    assert [int(r["frame"]) for r in frames] == list(range(0, 48, 6))
    shots = rows(out / "shots.csv")
    assert set(SHOT_COLUMNS) <= set(shots[0])
    assert [(int(s["start_frame"]), int(s["end_frame"])) for s in shots] == [(0, 23), (24, 47)]
    assert [int(r["shot"]) for r in frames] == [1] * 4 + [2] * 4
    summary = json.loads((out / "summary.json").read_text())
    assert summary["layout"]["name"] == "hsbs"
    assert summary["display"]["name"] == "tv-65" and summary["budget"]["rule"] == "sky"
    assert summary["matcher"]["name"] and summary["versions"]["comfortkit"]
    assert [s["verdict"] for s in summary["shots"]] == [s["verdict"] for s in shots]
    # venus pushed 30 px (4.7 %W at 640) back: far beyond Sky's 2 %W behind limit.
    assert shots[0]["verdict"] == "fail" and "behind" in shots[0]["reasons"]
    flagged = [f"shot_{int(s['shot']):03d}.png" for s in shots if s["verdict"] != "ok"]
    assert sorted(p.name for p in (out / "report").glob("shot_*.png")) == flagged
    for name in ("depth_script.png", "contact_sheet.png", *flagged):
        data = (out / "report" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert not list(out.rglob("*.part*")), "no temporary file is left behind"


@pytest.mark.slow  # several whole analyses
def test_sheets_option_picks_the_shot_sheets(two_shot_clip, tmp_path, cache_dir):
    for sheets, expected in (("all", ["shot_001.png", "shot_002.png"]), ("none", [])):
        out = tmp_path / sheets
        result = comfort("analyze", str(two_shot_clip.path), "-o", str(out), "--sheets", sheets, cache=cache_dir)
        assert result.returncode == 0, result.stderr
        assert sorted(p.name for p in (out / "report").glob("shot_*.png")) == expected
        assert (out / "report" / "contact_sheet.png").exists()
    assert_one_sentence(
        comfort("analyze", str(two_shot_clip.path), "-o", str(tmp_path / "o"), "--sheets", "some", cache=cache_dir),
        "--sheets must be",
    )


@pytest.mark.slow  # several whole analyses
def test_sampling_is_recorded_and_fixed_sampling_matches_every_due_frame(two_shot_clip, tmp_path, cache_dir):
    held = {}
    for sampling in ("adaptive", "fixed"):
        out = tmp_path / sampling
        args = ("analyze", str(two_shot_clip.path), "-o", str(out), "--analysis-fps", "8", "--sampling", sampling)
        result = comfort(*args, cache=cache_dir)
        assert result.returncode == 0, result.stderr
        summary = json.loads((out / "summary.json").read_text())
        with open(out / "frames.csv", newline="") as f:
            held[sampling] = [r["frame"] for r in csv.DictReader(f) if r["measured_frame"] != r["frame"]]
        assert summary["settings"]["sampling"] == sampling and summary["held_frames"] == len(held[sampling])
        said = " ".join((result.stdout + result.stderr).split())
        told = f"{len(held[sampling])} of the {summary['analysed_frames']} analysed frames lie in still stretches"
        assert (told in said) == bool(held[sampling]), said
    assert held["adaptive"] and not held["fixed"], "the still shots hold frames, unless sampling is fixed"


@pytest.mark.slow  # several whole analyses
def test_a_rerun_reuses_the_cache_and_a_lost_entry_is_recomputed(two_shot_clip, tmp_path, cache_dir):
    out = tmp_path / "out"
    assert comfort("analyze", str(two_shot_clip.path), "-o", str(out), cache=cache_dir).returncode == 0
    entries = sorted(cache_dir.rglob("frame_*.npz"))
    stamps = {p: p.stat().st_mtime_ns for p in entries}
    first = (out / "frames.csv").read_text()
    assert comfort("analyze", str(two_shot_clip.path), "-o", str(out), cache=cache_dir).returncode == 0
    assert {p: p.stat().st_mtime_ns for p in entries} == stamps, "a full cache is reused, not recomputed"
    assert (out / "frames.csv").read_text() == first
    entries[1].unlink()  # as if the run had been interrupted before this frame
    assert comfort("analyze", str(two_shot_clip.path), "-o", str(out), cache=cache_dir).returncode == 0
    assert entries[1].exists()
    assert all(p.stat().st_mtime_ns == stamps[p] for p in entries if p != entries[1])
    assert (out / "frames.csv").read_text() == first


def test_a_cut_list_replaces_detection(two_shot_clip, tmp_path, cache_dir):
    cuts = tmp_path / "cuts.txt"
    cuts.write_text("# my edit\n12\n30\n")
    out = tmp_path / "out"
    assert (
        comfort("analyze", str(two_shot_clip.path), "-o", str(out), "--cuts", str(cuts), cache=cache_dir).returncode
        == 0
    )
    assert [(int(s["start_frame"]), int(s["end_frame"])) for s in rows(out / "shots.csv")] == [
        (0, 11),
        (12, 29),
        (30, 47),
    ]


def test_the_real_top_bottom_clip_is_analysed(tmp_path, cache_dir, congo_tb):
    out = tmp_path / "congo"
    result = comfort(
        "analyze", str(congo_tb), "-o", str(out), "--analysis-fps", "0.5", "--display", "phone-6", cache=cache_dir
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["layout"]["name"] in ("tab", "htab")
    assert summary["video"]["frame_count"] == 300
    assert summary["analysed_frames"] == 5
    assert (out / "report" / "depth_script.png").exists()


def test_sample_runs_from_shipped_data(tmp_path, cache_dir):
    out = tmp_path / "sample"
    result = comfort("analyze", "--sample", "-o", str(out), cache=cache_dir)
    assert result.returncode == 0, result.stderr
    verdicts = [s["verdict"] for s in rows(out / "shots.csv")]
    assert len(verdicts) == 3 and verdicts[2] == "fail", "teddy's 6 %W range cannot fit Sky's 3 %W total"


def test_interrupt_leaves_no_half_written_output(tmp_path, cache_dir):
    clip = generate_clip(tmp_path / "long.mp4", [ShotSpec("teddy", 240, 30.0)], eye_width_px=640, eye_height_px=360)
    out = tmp_path / "out"
    env = os.environ | {"COMFORTKIT_CACHE_DIR": str(cache_dir)}
    process = subprocess.Popen(
        [sys.executable, "-m", "comfortkit", "analyze", str(clip.path), "-o", str(out), "--analysis-fps", "24"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # as in a terminal
    deadline = time.time() + 60
    while time.time() < deadline and len(list(cache_dir.rglob("frame_*.npz"))) < 5:
        time.sleep(0.1)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130
    assert "Traceback" not in stderr
    assert not (out / "frames.csv").exists() and not (out / "summary.json").exists()
    assert not list(out.rglob("*.part*")) and not list(cache_dir.rglob("*.part*"))
    done = len(list(cache_dir.rglob("frame_*.npz")))
    assert 5 <= done < 240, "the frames matched before the interrupt stay cached for the next run"


def test_missing_input(tmp_path, cache_dir):
    assert_one_sentence(
        comfort("analyze", str(tmp_path / "nope.mp4"), "-o", str(tmp_path / "o"), cache=cache_dir), "does not exist"
    )


def test_not_a_video(tmp_path, cache_dir):
    bogus = tmp_path / "film.mp4"
    bogus.write_bytes(os.urandom(4096))
    assert_one_sentence(comfort("analyze", str(bogus), "-o", str(tmp_path / "o"), cache=cache_dir), "not a video")


def test_unwritable_output_folder(two_shot_clip, tmp_path, cache_dir):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert_one_sentence(
        comfort("analyze", str(two_shot_clip.path), "-o", str(blocker / "out"), cache=cache_dir),
        "Cannot write to the output folder",
    )


def test_nonsensical_display_numbers(two_shot_clip, tmp_path, cache_dir):
    assert_one_sentence(
        comfort(
            "analyze", str(two_shot_clip.path), "-o", str(tmp_path / "o"), "--screen-width-m", "-2", cache=cache_dir
        ),
        "screen width",
    )


def test_unknown_budget_and_matcher(two_shot_clip, tmp_path, cache_dir):
    assert_one_sentence(
        comfort("analyze", str(two_shot_clip.path), "-o", str(tmp_path / "o"), "--budget", "lax", cache=cache_dir),
        "Unknown budget",
    )
    assert_one_sentence(
        comfort("analyze", str(two_shot_clip.path), "-o", str(tmp_path / "o"), "--matcher", "magic", cache=cache_dir),
        "Unknown matcher",
    )


@pytest.mark.slow  # a whole analysis
def test_odd_eye_width_is_analysed(tmp_path, cache_dir):
    clip = generate_clip(
        tmp_path / "odd.mp4", [ShotSpec("venus", 6, 10.0)], eye_width_px=321, eye_height_px=182, layout="sbs"
    )
    out = tmp_path / "o"
    result = comfort("analyze", str(clip.path), "-o", str(out), "--layout", "sbs", cache=cache_dir)
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "summary.json").read_text())["layout"]["eye_width_px"] == 321


def test_fail_on_sets_the_exit_status(two_shot_clip, tmp_path, cache_dir):
    result = comfort(
        "analyze", str(two_shot_clip.path), "-o", str(tmp_path / "o"), "--fail-on", "fail", cache=cache_dir
    )
    assert result.returncode == 3


def test_listings(cache_dir):
    displays = comfort("displays", cache=cache_dir)
    assert displays.returncode == 0
    for name in DISPLAY_PRESETS:  # the headset too (it is listed differently: its width comes from the content)
        assert name in displays.stdout
    assert "1.439" in displays.stdout  # 65" 16:9 is 1.439 m wide
    budgets = comfort("budgets", "--display", "tv-65", cache=cache_dir)
    assert budgets.returncode == 0 and all(name in budgets.stdout for name in BUDGET_RULES) and "3.03" in budgets.stdout
    matchers = comfort("matchers", cache=cache_dir)
    assert matchers.returncode == 0 and all(name in matchers.stdout for name in MATCHERS)


def test_weights_are_refused_for_a_classical_matcher_and_required_by_raft(two_shot_clip, tmp_path, cache_dir):
    weights = tmp_path / "w.pt"
    weights.write_bytes(b"x")
    assert_one_sentence(
        comfort(
            "analyze",
            str(two_shot_clip.path),
            "-o",
            str(tmp_path / "o"),
            "--matcher",
            "c2f",
            "--weights",
            str(weights),
            cache=cache_dir,
        ),
        "takes no weights",
    )
    assert_one_sentence(
        comfort(
            "analyze",
            str(two_shot_clip.path),
            "-o",
            str(tmp_path / "o"),
            "--matcher",
            "raft",
            "--weights",
            str(tmp_path / "missing.pt"),
            cache=cache_dir,
        ),
        "does not exist",
    )


def test_error_sentences_keep_their_brackets(two_shot_clip, tmp_path, cache_dir):
    """Rich markup must not eat '[display]' out of a message."""
    recipe = tmp_path / "bad.toml"
    recipe.write_text('description = "x"\n[display]\npreset = "tv-65"\nbogus = 1\n')
    assert_one_sentence(
        comfort(
            "reposition", str(two_shot_clip.path), "--recipe", str(recipe), "-o", str(tmp_path / "o"), cache=cache_dir
        ),
        "keys of [display] are",
    )
