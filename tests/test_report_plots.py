"""Report pictures: the contact sheet's tiles, pages and verdict colours; which shots get a sheet; a reused sheet
figure."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.groundtruth.synth import ShotSpec, generate_clip
from comfortkit.report import plots
from comfortkit.report.contact_sheets import CONTACT_CAPTION_PX, contact_sheets
from comfortkit.report.depth_script import held_steps
from comfortkit.report.figures import BEHIND_COLOUR, FRONT_COLOUR, VERDICT_COLOURS
from comfortkit.report.plots import sheet_shots, write_plots
from comfortkit.report.shot_sheet import ShotSheet


@pytest.fixture(scope="module")
def analysis(tmp_path_factory):
    """Against the 1° rule (±3.0 %W on tv-65): venus 30 px back (p1 -3.9 %W: fail), tsukuba 24 px back
    (p1..p99 -2.5..-0.1 %W: ok), venus again."""
    folder = tmp_path_factory.mktemp("plots")
    clip = generate_clip(
        folder / "three_shots.mp4",
        [ShotSpec("venus", 24, 30.0), ShotSpec("tsukuba", 24, 24.0), ShotSpec("venus", 24, 30.0)],
        eye_width_px=640,
        eye_height_px=360,
    )
    return analyze(clip.path, AnalysisSettings(budget="one-degree", analysis_fps=4.0, cache_root=folder / "cache"))


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i : i + 2], 16) for i in (1, 3, 5)])


def test_contact_sheet_pages_hold_every_shot_in_its_verdict_colour(analysis, tmp_path):
    assert len(analysis.shots) == 3
    pages = contact_sheets(analysis, tmp_path, columns=1, rows=2)
    assert [p.name for p in pages] == ["contact_sheet.png", "contact_sheet_2.png"]
    first, second = (cv2.cvtColor(cv2.imread(str(p)), cv2.COLOR_BGR2RGB) for p in pages)
    tile_h = (first.shape[0] - 4) // 2
    assert second.shape[0] == tile_h + 4, "the last page holds the one shot left"
    for image, row, shot in (
        (first, 0, analysis.shots[0]),
        (first, 1, analysis.shots[1]),
        (second, 0, analysis.shots[2]),
    ):
        caption = image[4 + row * tile_h + 2, 6:12]  # left of the caption text
        np.testing.assert_array_equal(caption, np.tile(_rgb(VERDICT_COLOURS[shot.verdict]), (6, 1)))
        thumbnail = image[4 + row * tile_h + CONTACT_CAPTION_PX + 5 : 4 + (row + 1) * tile_h - 5, 4:-4]
        assert thumbnail.std() > 10, "the shot's worst frame is shown"


def test_flagged_sheets_are_the_warn_and_fail_shots(analysis, tmp_path):
    assert [s.verdict for s in analysis.shots] == ["fail", "ok", "fail"]
    assert [s.shot for s in sheet_shots(analysis, "flagged")] == [1, 3]
    assert [s.shot for s in sheet_shots(analysis, "all")] == [1, 2, 3]
    written = write_plots(analysis, tmp_path / "report")
    assert sorted(p.name for p in written) == ["contact_sheet.png", "depth_script.png", "shot_001.png", "shot_003.png"]
    assert sorted(p.name for p in write_plots(analysis, tmp_path / "none", "none")) == [
        "contact_sheet.png",
        "depth_script.png",
    ]


def test_pictures_drawn_by_the_worker_pool_are_those_drawn_here(analysis, tmp_path, monkeypatch):
    """The pool draws the depth script and the sheets; every picture's bytes are those of one drawn in-process."""
    here = write_plots(analysis, tmp_path / "here", "all")
    monkeypatch.setattr(plots, "SHEETS_PER_WORKER", 1)  # 3 sheets: a pool of 2 workers (forkserver)
    monkeypatch.setattr(plots, "usable_cores", lambda: 2)
    ticks = []
    pooled = write_plots(analysis, tmp_path / "pool", "all", on_shot=lambda: ticks.append(1))
    assert [p.name for p in pooled] == [p.name for p in here] and len(ticks) == 3
    for a, b in zip(here, pooled):
        assert a.read_bytes() == b.read_bytes(), f"{a.name} differs when drawn by a worker"


@pytest.mark.slow  # a report drawn in a fresh interpreter
def test_a_process_whose_pictures_the_pool_draws_never_imports_matplotlib(analysis, tmp_path):
    """matplotlib costs about a second to import: the pool's processes have it (preloaded in the forkserver while
    the film is analysed), so the command's own process, which composes the contact sheets, need not."""
    import pickle
    import subprocess
    import sys

    (tmp_path / "analysis.pickle").write_bytes(pickle.dumps(analysis))
    script = f"""
import pickle, sys
from pathlib import Path
from comfortkit.report import plots
plots.SHEETS_PER_WORKER, plots.usable_cores = 1, lambda: 2
analysis = pickle.loads(Path({str(tmp_path / "analysis.pickle")!r}).read_bytes())
written = plots.write_plots(analysis, Path({str(tmp_path / "report")!r}), "all")
print(len(written), "matplotlib" in sys.modules)
"""
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["5", "False"], "depth script, contact sheet, 3 sheets; matplotlib not loaded"


def _colour_share(image_rgb: np.ndarray, hex_colour: str) -> float:
    return float(np.all(np.abs(image_rgb.astype(int) - _rgb(hex_colour)) <= 8, axis=2).mean())


def test_a_reused_sheet_figure_draws_a_shot_as_a_fresh_one_does(analysis, tmp_path):
    """One figure serves every sheet a process draws: nothing of the shot before may stay on it."""
    behind, in_budget = analysis.shots[0], analysis.shots[1]  # venus all behind (fail); tsukuba (ok)
    reused = ShotSheet(analysis)
    first = reused.write(behind, tmp_path / "first.png")
    again = reused.write(in_budget, tmp_path / "reused.png")
    fresh = ShotSheet(analysis).write(in_budget, tmp_path / "fresh.png")
    np.testing.assert_array_equal(cv2.imread(str(again)), cv2.imread(str(fresh)))
    sheet = cv2.cvtColor(cv2.imread(str(first)), cv2.COLOR_BGR2RGB)
    box = reused.boxes[reused.hist_ax]  # the histogram's axes in the sheet's pixels
    histogram = sheet[box.top : box.bottom, box.left : box.right]
    assert _colour_share(histogram, BEHIND_COLOUR) > 0.01, "venus lies behind the screen: blue bars"
    assert _colour_share(histogram, FRONT_COLOUR) < 0.002, "no red bars, only the front limit line"


def test_depth_bands_hold_each_value_to_the_next_analysed_frame_but_never_across_a_cut():
    """Analysed at 0.2, 0.7, 1.2 s (shot 1, to the cut at 1.5 s) and 3.1, 3.6 s (shot 4 from 3.0 s); shots 2 and 3
    (1.5-2.0 s, 2.0-3.0 s) have no analysed frame: nothing is drawn there."""
    x, (value,) = held_steps([0.2, 0.7, 1.2, 3.1, 3.6], [[1.0, 2.0, 3.0, 4.0, 5.0]], [1.5, 2.0, 3.0], 4.0)

    def shown_at(time_s):
        inside = [i for i in range(0, len(x) - 1) if x[i] <= time_s < x[i + 1] and x[i] < x[i + 1]]
        return value[inside[0]] if inside else None

    assert [shown_at(t) for t in (0.0, 0.5, 0.9, 1.4)] == [1.0, 1.0, 2.0, 3.0]  # the shot's first from its start
    assert shown_at(1.6) is None and shown_at(2.5) is None  # shot 1's last value stops at its cut
    assert [shown_at(t) for t in (3.0, 3.5, 3.9)] == [4.0, 4.0, 5.0]


def test_qc_arrows_keep_one_scale_so_a_field_near_zero_is_not_blown_up(analysis):
    panel = ShotSheet(analysis).qc
    limit_px = analysis.settings.qc_limits.vertical_limit_px(analysis.source.eye_height_px)
    field = lambda vertical_px: dict(roll_deg=0.0, scale_pct=0.0, keystone=0.0, vertical_px=vertical_px)  # noqa: E731
    near_zero, at_limit = (panel.vector_field(160, 90, field(v))[2] for v in (0.001, limit_px))
    assert near_zero == at_limit  # the limit is drawn 1/8 of the height long: 0.001 px stays invisible
    assert at_limit * limit_px * 90 / analysis.source.eye_height_px == pytest.approx(90 / 8)
    assert panel.vector_field(160, 90, field(10 * limit_px))[2] == pytest.approx(at_limit / 5)  # kept in the picture


def test_a_well_aligned_shot_says_no_measurable_offset_instead_of_drawing_dots(analysis, tmp_path):
    sheet = ShotSheet(analysis)
    canvas = sheet.figure.canvas
    canvas.restore_region(sheet.background)
    texts = sheet.qc.show(np.asarray(canvas.buffer_rgba()), analysis.shots[1])  # generated: the eyes are aligned
    assert any(t.text.startswith("no measurable vertical offset (at most") for t in texts)


def test_the_angle_plot_spans_the_shot_its_title_names(analysis, tmp_path):
    sheet = ShotSheet(analysis)
    shot = analysis.shots[1]
    sheet.write(shot, tmp_path / "sheet.png")
    assert sheet.time_ax.get_xlim() == (shot.start_s, shot.end_s)
    top = sheet.hist_ax.get_ylim()[1]
    assert top > max(sheet.front_bars.get_data().values.max(), sheet.behind_bars.get_data().values.max()) * 1.1
