"""Usage mistakes and bad, unusual or unwritable inputs, through the installed `comfort` entry point.

Each case must end with exit status 2 and one sentence on stderr (usage mistakes: click's usage
line and the problem), never "internal error", and write nothing. Most fail before any decoding.
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest
from conftest import assert_one_sentence, comfort

SHIPPED_VENUS = Path(__file__).resolve().parents[1] / "comfortkit" / "data" / "pairs" / "venus"


def assert_usage_error(result: subprocess.CompletedProcess, problem: str) -> None:
    assert result.returncode == 2, result.stderr
    assert "Usage: comfort" in result.stderr and problem in result.stderr, result.stderr
    assert "internal error" not in result.stderr and "Traceback" not in result.stderr


def files_under(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file()) if folder.exists() else []


# --- usage mistakes: click's usage line, the problem, exit 2 ---------------------------------------------


@pytest.mark.parametrize(
    "args, problem",
    [
        (("analyze", "x.mp4", "--bogus"), "No such option: --bogus"),
        (("reposition",), "Missing argument"),
        (("analyze", "x.mp4", "--width", "abc"), "Invalid value for '--width'"),
        (("frobnicate",), "No such command 'frobnicate'"),
        (("bench", "--width-px", "10"), "Invalid value for '--width-px'"),
    ],
)
def test_usage_mistakes_print_the_usage_line_and_exit_2(args, problem, tmp_path):
    result = comfort(*args, cache=tmp_path / "cache", cwd=tmp_path)
    assert_usage_error(result, problem)
    assert files_under(tmp_path) == []


def test_bare_comfort_shows_the_help_and_exits_2(tmp_path):
    result = comfort(cache=tmp_path / "cache", cwd=tmp_path)
    shown = result.stdout + result.stderr  # typer draws this help with rich, on stdout
    assert result.returncode == 2 and "Usage: comfort" in shown and "analyze" in shown
    assert "internal error" not in shown


@pytest.mark.parametrize(
    "args, shown",
    [
        (("--help",), "Usage: comfort"),
        (("displays",), "tv-65"),
        (("budgets",), "one-degree"),
        (("recipes",), "tv-sky"),
        (("matchers",), "c2f"),
    ],
)
def test_help_and_listings_are_results_on_stdout_with_a_quiet_stderr(args, shown, tmp_path):
    result = comfort(*args, cache=tmp_path / "cache")
    assert result.returncode == 0 and shown in result.stdout and result.stderr == ""


# --- analyze and reposition: every option, the cut list and the recipe before any decoding -----------------


def write_bytes(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


@pytest.mark.parametrize(
    "content, words",
    [
        ("12\n\u0661\u0662\n".encode(), ["Line 2", "not a frame number"]),  # Arabic-Indic digits
        ("12\n\u00b2\n".encode(), ["Line 2", "not a frame number"]),  # a superscript two
        (b"\x00\xff\xfe\x89PNG\r\n", ["not UTF-8 text"]),
        (b"12\n" + b"9" * 5000 + b"\n", ["Line 2", "not a frame number"]),  # beyond int()'s digit limit
        (b"12\n-5\n", ["Line 2"]),
    ],
)
def test_a_bad_cut_list_is_one_sentence_before_decoding(content, words, tiny_clip, tmp_path):
    cuts = write_bytes(tmp_path / "cuts.txt", content)
    out = tmp_path / "out"
    command = "reposition" if b"\x00" in content else "analyze"  # both commands read it the same way
    result = comfort(command, str(tiny_clip.path), "--cuts", str(cuts), "-o", str(out), cache=tmp_path / "cache")
    assert_one_sentence(result, "ut list", *words)
    assert not out.exists()


def test_a_missing_cut_list_is_reported_before_decoding(tiny_clip, tmp_path):
    out = tmp_path / "out"
    started = time.perf_counter()
    result = comfort(
        "analyze", str(tiny_clip.path), "--cuts", str(tmp_path / "nope.txt"), "-o", str(out), cache=tmp_path / "cache"
    )
    assert_one_sentence(result, "does not exist")
    assert not out.exists() and not (tmp_path / "cache").exists()  # nothing decoded, nothing cached
    assert time.perf_counter() - started < 30  # generous: no decode (the issue saw 17 s of decoding first)


@pytest.mark.parametrize(
    "args, words",
    [
        (("--max-jump-pct", "nan"), ["--max-jump-pct"]),
        (("--max-jump-pct", "-1"), ["--max-jump-pct"]),
        (("--cut-threshold", "-5"), ["--cut-threshold"]),
        (("--cut-threshold", "inf"), ["--cut-threshold"]),
        (("--analysis-fps", "nan"), ["--analysis-fps"]),
        (("--sampling", "sometimes"), ["--sampling must be adaptive or fixed"]),
        (("--width", "10"), ["--width"]),
        (("--budget", "lenient"), ["Unknown budget"]),
        (("--matcher", "magic"), ["Unknown matcher"]),
    ],
)
def test_nonsense_analyze_options_are_refused_up_front(args, words, tiny_clip, tmp_path):
    out = tmp_path / "out"
    result = comfort("analyze", str(tiny_clip.path), *args, "-o", str(out), cache=tmp_path / "cache")
    assert_one_sentence(result, *words)
    assert not out.exists() and not (tmp_path / "cache").exists()


@pytest.mark.parametrize(
    "recipe, words",
    [
        (b'[budget]\nrule = "sky"\nfront_max_pct = 5.0\n', ["budget.front_max_pct", "looser than the sky rule"]),
        (b'[budget]\nrule = "sky"\nbehind_max_pct = 2.5\n', ["budget.behind_max_pct", "looser than the sky rule"]),
        (b'description = "caf\xe9"\n', ["not UTF-8"]),
    ],
)
def test_a_bad_recipe_file_is_one_sentence(recipe, words, tmp_path):
    path = write_bytes(tmp_path / "mine.toml", recipe)
    assert_one_sentence(comfort("recipes", "show", str(path), cache=tmp_path / "cache"), *words)


def test_reposition_refuses_a_bad_recipe_before_anything_is_written(tiny_clip, tmp_path):
    path = write_bytes(tmp_path / "mine.toml", b'[budget]\nrule = "sky"\nfront_max_pct = 5.0\n')
    out = tmp_path / "out"
    result = comfort("reposition", str(tiny_clip.path), "--recipe", str(path), "-o", str(out), cache=tmp_path / "cache")
    assert_one_sentence(result, "budget.front_max_pct", "looser")
    assert not out.exists() and not (tmp_path / "cache").exists()


# --- unwritable places: a read-only folder, a full disk -------------------------------------------------------


@contextlib.contextmanager
def tmpfs(folder: Path, options: str) -> Iterator[Path]:
    """A tmpfs mounted on ``folder`` for the block (skips without root or mount), always unmounted after."""
    folder.mkdir(parents=True, exist_ok=True)
    if (
        os.geteuid() != 0
        or subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True).returncode
        != 0
    ):
        pytest.skip("needs root and `mount -t tmpfs` for a read-only or full file system")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], check=True)


@pytest.fixture()
def read_only_folder(tmp_path):
    """A folder on a read-only tmpfs (root ignores permission bits, so chmod would prove nothing)."""
    with tmpfs(tmp_path / "read-only", "ro,size=1m") as folder:
        yield folder


def fill(folder: Path, leave_kib: int = 0) -> None:
    """Fill the 256 KiB tmpfs at ``folder`` up to ``leave_kib`` KiB from its end."""
    with open(folder / "filler", "wb", buffering=0) as f:
        try:
            f.write(b"\0" * (256 - leave_kib) * 1024)
        except OSError:
            pass  # full: as wanted


@pytest.fixture()
def small_disk(tmp_path):
    """A folder on a 256 KiB tmpfs."""
    with tmpfs(tmp_path / "small", "size=256k") as folder:
        yield folder


def test_a_read_only_cache_dir_is_named(read_only_folder, tiny_clip, tmp_path):
    out = tmp_path / "out"
    result = comfort(
        "analyze",
        str(tiny_clip.path),
        "--cache-dir",
        str(read_only_folder / "cache"),
        "-o",
        str(out),
        cache=tmp_path / "c",
    )
    assert_one_sentence(result, "--cache-dir", str(read_only_folder / "cache"))
    assert not out.exists()


def test_a_full_cache_dir_is_named(small_disk, tiny_clip, tmp_path):
    fill(small_disk)
    out = tmp_path / "out"
    result = comfort(
        "analyze", str(tiny_clip.path), "--cache-dir", str(small_disk), "-o", str(out), cache=tmp_path / "c"
    )
    assert_one_sentence(result, "--cache-dir", "No space left on device")
    assert files_under(out) == []
    assert not list(small_disk.rglob("*.part*"))


def test_a_full_disk_while_analysing_is_one_sentence(small_disk, tiny_clip, tmp_path):
    fill(small_disk, leave_kib=24)  # the tables fit, the report pictures do not
    result = comfort("analyze", str(tiny_clip.path), "-o", str(small_disk / "out"), cache=tmp_path / "cache")
    assert_one_sentence(result, "disk is full")
    assert not [p for p in files_under(small_disk) if ".part" in p.name]  # nothing half-written


@pytest.mark.slow  # a reposition on a small disk
def test_a_full_disk_while_repositioning_is_one_sentence(small_disk, tiny_clip, tmp_path):
    fill(small_disk, leave_kib=64)  # the trajectory and its report fit, the videos do not
    result = comfort(
        "reposition",
        str(tiny_clip.path),
        "-o",
        str(small_disk / "out"),
        "--preset",
        "ultrafast",
        cache=tmp_path / "cache",
    )
    assert_one_sentence(result, "disk is full")
    assert not [p for p in files_under(small_disk) if ".part" in p.name]


def test_a_read_only_output_folder_is_one_sentence(read_only_folder, tiny_clip, tmp_path):
    result = comfort("analyze", str(tiny_clip.path), "-o", str(read_only_folder / "out"), cache=tmp_path / "cache")
    assert_one_sentence(result, "--out")


# --- bench: outputs checked before the benchmark, pairs checked as they load -------------------------------


def venus_pair(*, gt: Path | None = None) -> str:
    return f"{SHIPPED_VENUS / 'left.png'},{SHIPPED_VENUS / 'right.png'},{gt or SHIPPED_VENUS / 'disp_left_x8.pgm'}"


def test_bench_outputs_are_checked_before_it_runs(read_only_folder, tmp_path):
    a_file = write_bytes(tmp_path / "taken.md", b"keep me")
    cache = tmp_path / "cache"
    for args, words in [
        (("--out", str(a_file)), ["--out"]),
        (("--json", str(read_only_folder / "bench.json")), ["--json"]),
        (("--out", str(read_only_folder / "report")), ["--out"]),
        (("--json", str(tmp_path)), ["--json", "is a folder"]),
    ]:
        started = time.perf_counter()
        result = comfort("bench", "--matcher", "c2f", *args, cache=cache)
        assert_one_sentence(result, *words)
        assert time.perf_counter() - started < 20  # refused before the benchmark, not after it
    assert a_file.read_bytes() == b"keep me"
    assert files_under(read_only_folder) == []


@pytest.mark.parametrize(
    "args, words",
    [
        (("--deltas-px", "nan"), ["--deltas-px"]),
        (("--deltas-px", "5000"), ["--deltas-px", "5000"]),
        (("--deltas-px", "1,two"), ["--deltas-px"]),
    ],
)
def test_bench_refuses_nonsense_shifts(args, words, tmp_path):
    out = tmp_path / "out"
    assert_one_sentence(
        comfort("bench", "--matcher", "c2f", *args, "--out", str(out), cache=tmp_path / "cache"), *words
    )
    assert not out.exists()


def test_bench_refuses_an_all_zero_mask_and_a_colour_photo_as_ground_truth(tmp_path):
    mask = tmp_path / "mask.png"
    cv2.imwrite(str(mask), np.zeros(cv2.imread(str(SHIPPED_VENUS / "left.png")).shape[:2], np.uint8))
    result = comfort(
        "bench",
        "--matcher",
        "c2f",
        "--pair",
        venus_pair(),
        "--gt-scale",
        "8",
        "--mask",
        str(mask),
        cache=tmp_path / "c",
    )
    assert_one_sentence(result, "marks no pixel")
    photo = SHIPPED_VENUS / "left.png"  # an RGB photo where the disparity map should be
    result = comfort(
        "bench", "--matcher", "c2f", "--pair", venus_pair(gt=photo), "--gt-scale", "8", cache=tmp_path / "c"
    )
    assert_one_sentence(result, "colour image")


# --- train: every option before torch is imported ---------------------------------------------------------


@pytest.mark.parametrize(
    "args, words",
    [
        (("--lr", "-1"), ["--lr"]),
        (("--lr", "nan"), ["--lr"]),
        (("--crop", "0x0"), ["--crop"]),
        (("--crop", "tall"), ["--crop"]),
    ],
)
def test_train_refuses_nonsense_options(args, words, tmp_path):
    out = tmp_path / "run"
    assert_one_sentence(comfort("train", str(SHIPPED_VENUS), "--out", str(out), *args, cache=tmp_path / "c"), *words)
    assert not out.exists()


def test_train_out_that_is_a_file(tmp_path):
    a_file = write_bytes(tmp_path / "run", b"keep me")
    assert_one_sentence(comfort("train", str(SHIPPED_VENUS), "--out", str(a_file), cache=tmp_path / "c"), "--out")
    assert a_file.read_bytes() == b"keep me"


# --- accepted, but said: a cut beyond the clip ------------------------------------------------------------------


def test_a_cut_beyond_the_last_frame_is_a_warning_in_the_output_and_summary(tiny_clip, tmp_path):
    cuts = write_bytes(tmp_path / "cuts.txt", b"12\n5000\n")
    out = tmp_path / "out"
    result = comfort("analyze", str(tiny_clip.path), "--cuts", str(cuts), "-o", str(out), cache=tmp_path / "cache")
    assert result.returncode == 0, result.stderr
    assert "warning:" in result.stderr and "5000" in result.stderr and "beyond the last frame (23)" in result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert any("5000" in w and "beyond the last frame" in w for w in summary["warnings"])
    assert [(s["start_frame"], s["end_frame"]) for s in summary["shots"]] == [(0, 11), (12, 23)]
    assert "shot" in result.stdout and "shot" not in result.stderr.replace("shots", "")  # the table is a result: stdout
