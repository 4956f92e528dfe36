"""`comfort analyze` on a catalogue: a manifest, several inputs or a folder; catalogue.csv and catalogue.html;
resumable titles; --workers/--scheduler refused up front."""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote

import pytest
from browser import chromium, why_no_chromium
from conftest import assert_one_sentence, comfort
from test_cli_analyze import rows

from comfortkit.groundtruth.synth import ShotSpec, generate_clip

NO_CHROMIUM = why_no_chromium()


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


@pytest.mark.slow  # several whole analyses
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


@pytest.mark.slow  # several whole analyses
def test_a_title_finished_with_other_settings_or_an_older_cut_list_is_analysed_again(films, tmp_path, cache_dir):
    cuts = films / "beta_cuts.txt"
    cuts.write_text("10\n")
    manifest = films / "with_cuts.csv"
    manifest.write_text("path,cuts\nalpha.mp4,\nbeta.mp4,beta_cuts.txt\n")
    out = tmp_path / "catalogue"
    args = ("analyze", str(manifest), "--out", str(out), "--analysis-fps", "2", "--width", "128")
    assert comfort(*args, cache=cache_dir).returncode == 0
    said = lambda run: " ".join(run.stderr.split())  # noqa: E731 (rich wraps its lines)
    budget = comfort(*args, "--budget", "one-degree", cache=cache_dir)  # every title's verdicts may change
    assert budget.returncode == 0, budget.stderr
    assert said(budget).count("with other settings or an older cut list: analysing again") == 2, budget.stderr
    for title in ("alpha", "beta"):
        assert json.loads((out / title / "summary.json").read_text())["budget"]["rule"] == "one-degree"
    same = comfort(*args, "--budget", "one-degree", cache=cache_dir)
    assert said(same).count("finished by an earlier run") == 2, same.stderr
    cuts.write_text("5\n")  # edited after beta's run
    edited = comfort(*args, "--budget", "one-degree", cache=cache_dir)
    assert "alpha: finished by an earlier run" in said(edited) and "beta: analysed by an earlier run" in said(edited)
    assert [s["start_frame"] for s in json.loads((out / "beta" / "summary.json").read_text())["shots"]] == [0, 5]


@pytest.mark.slow  # several whole analyses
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
    assert_one_sentence(run, complaint, before_decoding=True)
    assert not (tmp_path / "out").exists()


@pytest.mark.slow  # several whole analyses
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


class Page(HTMLParser):
    """The rows of a page's table body (each cell's text and links) and every element's tag and attributes."""

    def __init__(self):
        super().__init__()
        self.rows: list[list[dict]] = []
        self.tags: list[tuple[str, dict]] = []
        self.in_body = self.in_cell = False

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag == "tbody":
            self.in_body = True
        elif self.in_body and tag == "tr":
            self.rows.append([])
        elif self.in_body and tag == "td":
            self.rows[-1].append({"text": "", "links": []})
            self.in_cell = True
        elif self.in_body and tag == "a":
            self.rows[-1][-1]["links"].append(dict(attrs)["href"])

    def handle_endtag(self, tag):
        self.in_body &= tag != "tbody"
        self.in_cell &= tag != "td"

    def handle_data(self, data):
        if self.in_body and self.in_cell:
            self.rows[-1][-1]["text"] += data


ODD = '<b>&"x'
"""A title whose name is markup: it must stay text in catalogue.html."""


@pytest.fixture(scope="module")
def html_catalogue(films, tmp_path_factory) -> Path:
    """A folder of two titles (one named ODD) analysed as a catalogue; its --out."""
    root = tmp_path_factory.mktemp("html")
    folder = root / "titles"
    folder.mkdir()
    (folder / f"{ODD}.mp4").write_bytes((films / "alpha.mp4").read_bytes())
    (folder / "beta.mp4").write_bytes((films / "beta.mp4").read_bytes())
    out = root / "out"
    args = ("analyze", str(folder), "--out", str(out), "--analysis-fps", "2", "--width", "128", "--sheets", "none")
    run = comfort(*args, "--budget", "zone-of-comfort", cache=root / "cache")  # ODD: 1 ok, 1 fail
    assert run.returncode == 0, run.stderr
    return out


def test_catalogue_html_has_a_row_per_title_with_its_counts_links_and_escaped_text(html_catalogue):
    out = html_catalogue
    text = (out / "catalogue.html").read_text()
    page = Page()
    page.feed(text)
    assert not any(tag == "b" for tag, _ in page.tags)  # the title's markup stayed text
    assert not any("src" in attrs or tag == "link" for tag, attrs in page.tags) and "http" not in text
    table = rows(out / "catalogue.csv")
    assert [cells[0]["text"] for cells in page.rows] == [r["title"] for r in table] == [ODD, "beta"]
    for cells, row in zip(page.rows, table):
        summary = json.loads((out / row["title"] / "summary.json").read_text())
        counts = [int(cells[i]["text"]) for i in (3, 4, 5, 6)]
        assert counts == [len(summary["shots"]), *(summary["counts"][v] for v in ("ok", "warn", "fail"))]
        assert cells[1]["text"] == summary["input"] and cells[7]["text"] == summary["verdict"]
        assert (cells[8]["text"], cells[9]["text"]) == (row["worst_shot"], row["worst_reason"])
        links = [link for cell in cells for link in cell["links"]]
        assert (
            links[0] == links[0].split("#")[0]
            and (out / unquote(links[0])).resolve() == (out / row["title"] / "report" / "index.html").resolve()
        )
        assert all((out / unquote(link.split("#")[0])).is_file() for link in links)
        assert len(links) == (2 if row["worst_shot"] else 1)
    assert any(row["worst_shot"] for row in table), "no title has a flagged shot to link to"
    assert any(row["ok_shots"] != "0" for row in table), "no ok shot: the ok column is not told from the others"


@pytest.mark.skipif(NO_CHROMIUM is not None, reason=NO_CHROMIUM or "")
def test_catalogue_html_sorts_by_a_clicked_column_in_a_browser(html_catalogue):
    titles = "return [...document.querySelectorAll('#titles tbody tr')].map(r => r.cells[0].textContent);"
    driver = chromium()
    try:
        driver.get((html_catalogue / "catalogue.html").resolve().as_uri())
        assert driver.execute_script(titles) == [ODD, "beta"]
        duration = driver.find_element("xpath", "//th[text()='duration s']")
        duration.click()  # longest first: ODD has 32 frames, beta 20
        assert driver.execute_script(titles) == [ODD, "beta"]
        duration.click()
        assert driver.execute_script(titles) == ["beta", ODD]
        assert not [entry for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]
    finally:
        driver.quit()
