"""Every script in examples/ runs on the public API (``import comfortkit``) and prints what it promises."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import comfortkit
from comfortkit.groundtruth.synth import ShotSpec, generate_clip

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NUMBER = r"([+-]\d+\.\d+)"


def run_example(name: str, *args, cwd: Path) -> str:
    """Run examples/<name> as a script with its own interpreter; its stdout (a failure shows its stderr)."""
    environment = {**os.environ, "COMFORTKIT_CACHE_DIR": str(cwd / "cache")}
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *map(str, args)],
        cwd=cwd,
        env=environment,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


@pytest.fixture(scope="module")
def two_shot_clip(tmp_path_factory):
    """Two 24-frame shots (long enough for the cut detector), 320 px per eye: quick to analyse and render."""
    return generate_clip(
        tmp_path_factory.mktemp("examples") / "film_hsbs.mp4",
        [ShotSpec("tsukuba", 24, 10.0), ShotSpec("venus", 24, 20.0)],
        eye_width_px=320,
        eye_height_px=180,
    )


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_examples_import_only_the_public_api(script):
    tree = ast.parse((EXAMPLES / script).read_text(encoding="utf-8"))
    imported = {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    imported |= {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert {name for name in imported if name.startswith("comfortkit")} == {"comfortkit"}
    used = {
        node.attr
        for node in ast.walk(tree)
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "comfortkit"
    }
    assert used and used <= set(comfortkit.__all__), used - set(comfortkit.__all__)


def test_every_example_is_run_here():
    tested = set(re.findall(r'run_example\(\s*"([\w.]+)"', Path(__file__).read_text(encoding="utf-8")))
    assert tested == {p.name for p in EXAMPLES.glob("*.py")}


def test_make_ground_truth_clip(tmp_path):
    out = run_example("make_ground_truth_clip.py", tmp_path / "clip.mp4", "--eye-width-px", 320, cwd=tmp_path)
    assert (tmp_path / "clip.mp4").stat().st_size > 0
    assert "cuts at [48, 96]" in out or "cuts at (48, 96)" in out
    assert len(re.findall(r"^frame +\d+ shot \d", out, re.M)) == 12  # every 12th of 144 frames


def test_analyze_in_python_finds_the_true_ranges(two_shot_clip, tmp_path):
    out = run_example(
        "analyze_in_python.py", two_shot_clip.path, "--display", "tv-55", "--budget", "one-degree", cwd=tmp_path
    )
    assert "budget one-degree" in out
    shots = re.findall(rf"^shot +(\d+) frames \d+-\d+: {NUMBER} \.\. {NUMBER} %W", out, re.M)
    assert len(shots) == 2
    for shot, p1, p99 in shots:
        truths = [t for t in two_shot_clip.truth if t.shot == int(shot)]
        assert float(p1) == pytest.approx(min(t.disp_p1_pct for t in truths), abs=0.5)
        assert float(p99) == pytest.approx(max(t.disp_p99_pct for t in truths), abs=0.5)


def test_reposition_in_python_writes_the_outputs_and_fits_the_budget(two_shot_clip, tmp_path):
    out = run_example("reposition_in_python.py", two_shot_clip.path, "--out", tmp_path / "out", cwd=tmp_path)
    stem = Path(two_shot_clip.path).stem
    for name in ("zdp.csv", "report/index.html", f"{stem}.sbs.mp4", f"{stem}.anaglyph.mp4"):
        assert (tmp_path / "out" / name).is_file(), name
    limits = comfortkit.load_recipe("tv-sky").limits
    after = re.findall(rf"%W before, {NUMBER} \.\. {NUMBER} %W after", out)
    assert len(after) == 2
    for low, high in after:
        assert -limits.behind_max_pct - 0.1 <= float(low) and float(high) <= limits.front_max_pct + 0.1


def test_bench_in_python_scores_every_delta(tmp_path):
    out = run_example("bench_in_python.py", "--width-px", 320, "--pair", "tsukuba", cwd=tmp_path)
    rows = re.findall(r"^c2f +tsukuba +Δ +([+-]\d+) px: EPE (\d+\.\d+) px", out, re.M)
    assert [int(delta) for delta, _ in rows] == [-5, 0, 5, 8, 11]  # the paper's Δ at 960 px, scaled to 320 px
    assert all(float(epe) < 3.0 for _, epe in rows)
