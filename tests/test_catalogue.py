"""`comfort analyze` on a catalogue: a manifest, several inputs or a folder; catalogue.csv; resumable titles;
--workers/--scheduler refused up front."""

from __future__ import annotations

import json

import pytest
from test_cli_analyze import comfort, rows

from comfortkit.synth import ShotSpec, generate_clip


@pytest.fixture(scope="module")
def films(tmp_path_factory):
    folder = tmp_path_factory.mktemp("films")
    generate_clip(
        folder / "alpha.mp4",
        [ShotSpec("tsukuba", 16, 10.0), ShotSpec("venus", 16, 20.0)],
        eye_width_px=256,
        eye_height_px=144,
    )
    generate_clip(folder / "beta.mp4", [ShotSpec("teddy", 20, 30.0)], eye_width_px=256, eye_height_px=144)
    return folder


def test_a_manifest_gives_one_folder_per_title_and_a_catalogue_that_resumes(films, tmp_path, cache_dir):
    manifest = films / "titles.csv"
    manifest.write_text("path,budget,display\nalpha.mp4,,\nbeta.mp4,one-degree,cinema\n")
    out = tmp_path / "catalogue"
    args = ("analyze", str(manifest), "--out", str(out), "--analysis-fps", "2", "--width", "128")
    run = comfort(*args, cache=cache_dir)
    assert run.returncode == 0, run.stderr
    table = rows(out / "catalogue.csv")
    assert [r["title"] for r in table] == ["alpha", "beta"]
    for row in table:
        summary = json.loads((out / row["title"] / "summary.json").read_text())
        assert int(row["shots"]) == len(summary["shots"]) and row["verdict"] == summary["verdict"]
        assert float(row["duration_s"]) == pytest.approx(
            summary["video"]["frame_count"] / summary["video"]["fps"], abs=1e-3
        )
    assert [int(r["shots"]) for r in table] == [2, 1]
    beta = json.loads((out / "beta" / "summary.json").read_text())
    assert beta["display"]["name"] == "cinema" and beta["budget"]["rule"] == "one-degree"

    kept = (out / "beta" / "summary.json").stat().st_mtime_ns
    (out / "alpha" / "summary.json").unlink()  # alpha was interrupted before it finished
    again = comfort(*args, cache=cache_dir)
    assert again.returncode == 0, again.stderr
    assert "beta: finished by an earlier run" in again.stderr and "alpha: finished" not in again.stderr
    assert (out / "beta" / "summary.json").stat().st_mtime_ns == kept
    assert rows(out / "catalogue.csv") == table


def test_several_inputs_with_one_name_get_folders_apart(films, tmp_path, cache_dir):
    twin = tmp_path / "again"
    twin.mkdir()
    (twin / "alpha.mp4").write_bytes((films / "alpha.mp4").read_bytes())
    out = tmp_path / "out"
    run = comfort(
        "analyze",
        str(films / "alpha.mp4"),
        str(twin / "alpha.mp4"),
        "--out",
        str(out),
        "--analysis-fps",
        "1",
        "--width",
        "128",
        "--no-qc",
        cache=cache_dir,
    )
    assert run.returncode == 0, run.stderr
    assert [r["title"] for r in rows(out / "catalogue.csv")] == ["alpha", "alpha-2"]


@pytest.mark.parametrize(
    "manifest, complaint",
    [
        ("film,budget\nalpha.mp4,sky\n", "needs a header"),
        ("path\nnowhere.mp4\n", "does not exist"),
        ("path,budget\nalpha.mp4,loose\n", "budget"),
    ],
)
def test_a_bad_manifest_is_one_sentence_before_any_decoding(films, tmp_path, cache_dir, manifest, complaint):
    path = films / f"bad_{abs(hash(manifest))}.csv"
    path.write_text(manifest)
    run = comfort("analyze", str(path), "--out", str(tmp_path / "out"), cache=cache_dir)
    assert run.returncode == 2 and complaint in " ".join(run.stderr.split()) and "Traceback" not in run.stderr
    assert not (tmp_path / "out").exists()


def test_workers_and_scheduler_are_checked_before_decoding(films, tmp_path, cache_dir):
    bad_workers = comfort(
        "analyze", str(films / "alpha.mp4"), "--out", str(tmp_path / "a"), "--workers", "0", cache=cache_dir
    )
    assert bad_workers.returncode == 2 and "--workers must be" in " ".join(bad_workers.stderr.split())
    pytest.importorskip("distributed")
    nowhere = comfort(
        "analyze",
        str(films / "alpha.mp4"),
        "--out",
        str(tmp_path / "b"),
        "--scheduler",
        "tcp://127.0.0.1:9",
        cache=cache_dir,
    )
    assert (
        nowhere.returncode == 2
        and "Cannot reach the Dask scheduler" in " ".join(nowhere.stderr.split())
        and "Traceback" not in nowhere.stderr
    )
    assert not (tmp_path / "b").exists()
