"""The small QC validation matrix (comfortkit/groundtruth/qc_matrix.py): every scene reachable, clean and with one
defect at twice its limit, motions turning; no false alarm of any measure, every defect found where its measure is
made."""

from __future__ import annotations

import json
import math

import pytest
from conftest import SHARED_DATA

from comfortkit.groundtruth import qc_matrix as validation

EYE_W, EYE_H, FRAMES = 480, 272, 36


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    pairs_folder = SHARED_DATA / "pairs"
    pairs = validation.scenes(pairs_folder if pairs_folder.is_dir() else None)
    cases = validation.small_matrix(pairs)
    return validation.run_cases(
        cases,
        pairs,
        tmp_path_factory.mktemp("matrix"),
        EYE_W,
        EYE_H,
        frames=FRAMES,
        shots_per_clip=len(cases),
        grain_seed=1,  # the same grain whatever ran before in this process
    )


def test_every_scene_is_in_the_matrix(results):
    scenes = {r.case.scene for r in results}
    assert {"tsukuba", "venus", "teddy", "motorcycle", *validation.SMOOTH_SCENES} <= scenes
    if (SHARED_DATA / "pairs" / "books").is_dir():
        assert {"art", "books", "dolls", "laundry"} <= scenes


def test_no_false_alarm_on_clean_shots_nor_across_measures(results):
    for r in results:
        targets = validation.TARGETS.get(r.case.defect, ())
        wrong = [m for m in r.flagged if m not in targets]
        assert not wrong, f"{r.case} flagged for {wrong}: {r.notes}"


def test_each_defect_is_found_where_its_measure_is_made(results):
    for r in results:
        if r.case.defect == "clean":
            continue
        made = [m for m in validation.MEASURES if m.name in validation.TARGETS[r.case.defect]]
        if all(validation._measured(r, m) for m in made):
            assert set(r.flagged) & set(validation.TARGETS[r.case.defect]), f"{r.case} missed: {r.values} {r.notes}"


def test_measured_values_are_within_their_tolerances(results):
    for measure in validation.MEASURES:
        if measure.tolerance is None:
            continue
        judged = [r for r in results if r.case.defect not in ("identical", "frozen", "swapped")]
        errors = [
            abs(r.values[measure.name] - r.truth[measure.name]) for r in judged if math.isfinite(r.values[measure.name])
        ]
        within = sum(e <= measure.tolerance for e in errors)
        assert within >= 0.9 * len(errors), (measure.name, sorted(errors)[-3:])


def test_the_matrix_matches_at_the_width_it_is_given(tmp_path):
    pairs = validation.scenes(None)
    clean = next(c for c in validation.small_matrix(pairs) if c.defect == "clean")
    (result,) = validation.run_cases([clean], pairs, tmp_path, 320, 192, frames=6, matching_width_px=96)
    assert result.case == clean
    (key_file,) = (tmp_path / "cache").glob("*/key.json")
    assert json.loads(key_file.read_text())["width_px"] == 96  # the analysis cached under its matching width
