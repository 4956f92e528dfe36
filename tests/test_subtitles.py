"""Subtitles placed in depth on generated clips with exact depth: every frame of a cue in front of the truth in its
box by the margin, cues split at cuts, a scene behind the screen, a scene in front of the budget (flagged, or moved
to the top), depth that exists checked, burned-in text at the cue's disparity, and bad input refused."""

from __future__ import annotations

import csv
from pathlib import Path

import cv2
import numpy as np
import pytest
from conftest import assert_one_sentence, comfort

from comfortkit.groundtruth.synth import Pan, ShotSpec, generate_clip
from comfortkit.io.pairs import StereoPair
from comfortkit.subtitling.run import place_subtitles

EYE_W, EYE_H, FPS = 640, 360, 24.0
MARGIN = 0.3
TOLERANCE_PCT = 0.15
"""How far the chosen depth may fall short of truth + margin: the matcher's p99 error in a small box."""
CROSSING_PAN = Pan(horizontal_px_per_frame=-8.0, vertical_px=0.0)
CROSSING_FRAMES = 30
BEHIND_FRAMES = 36


def texture(height: int, width: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    noise = rng.integers(0, 255, (height // 4 + 1, width // 4 + 1, 3), dtype=np.uint8)
    return cv2.resize(noise, (width, height), interpolation=cv2.INTER_CUBIC)


def crossing_pair() -> tuple[StereoPair, tuple[int, int]]:
    """Background 6 px behind the screen; a block 12 px in front, left of the subtitle box at first: the pan
    carries it across the box during the cue. The canvas is exactly the clip's (no resize: the truth is exact)."""
    mx, my = CROSSING_PAN.margin_px(CROSSING_FRAMES)
    height, width = EYE_H + 2 * my, EYE_W + 2 * mx
    left = texture(height, width, 1)
    disparity = np.full((height, width), -6.0, np.float32)
    y0, x0 = my + EYE_H - 60, mx + 40
    left[y0 : y0 + 50, x0 : x0 + 90] = texture(50, 90, 2)
    disparity[y0 : y0 + 50, x0 : x0 + 90] = 12.0
    return StereoPair("crossing", left, left, disparity), (mx, my)


def slope_pair() -> StereoPair:
    """A floor that comes towards the viewer: 10 px behind at the top, 40 px in front at the bottom."""
    left = texture(EYE_H, EYE_W, 3)
    rows = np.linspace(-10.0, 40.0, EYE_H, dtype=np.float32)[:, None]
    return StereoPair("slope", left, left, np.repeat(rows, EYE_W, axis=1))


def behind_pair() -> StereoPair:
    left = texture(EYE_H, EYE_W, 4)
    return StereoPair("behind", left, left, np.full((EYE_H, EYE_W), -9.0, np.float32))


@pytest.fixture(scope="module")
def clip(tmp_path_factory: pytest.TempPathFactory):
    """Shots: the block crossing (frames 0-29), wholly behind the screen (30-65), the slope (66-89)."""
    folder = tmp_path_factory.mktemp("subtitles")
    crossing, margins = crossing_pair()
    pairs = {"crossing": crossing, "slope": slope_pair(), "behind": behind_pair()}
    shots = [
        ShotSpec("crossing", CROSSING_FRAMES, 0.0, pan=CROSSING_PAN),
        ShotSpec("behind", BEHIND_FRAMES, 0.0),
        ShotSpec("slope", 24, 0.0),
    ]
    generated = generate_clip(folder / "film.mp4", shots, EYE_W, EYE_H, layout="sbs", fps=FPS, pairs=pairs, crf=12)
    return folder, generated, pairs, margins


def truth_in_box(pairs, margins, frame: int, box: tuple[int, int, int, int]) -> float:
    """The true p99 disparity (%W) inside the box on film frame ``frame``."""
    x, y, w, h = box
    if frame < CROSSING_FRAMES:
        dx, _ = CROSSING_PAN.offset_px(frame, CROSSING_FRAMES)
        mx, my = margins
        seen = pairs["crossing"].disparity_px[my : my + EYE_H, mx + int(round(dx)) :][:, :EYE_W]
    else:
        seen = pairs["behind" if frame < CROSSING_FRAMES + BEHIND_FRAMES else "slope"].disparity_px
    return float(np.percentile(seen[y : y + h, x : x + w], 99)) * 100 / EYE_W


def write_srt(path: Path, cues: list[tuple[float, float, str]]) -> Path:
    blocks = []
    for number, (start, end, text) in enumerate(cues, start=1):
        stamp = lambda s: f"00:00:{int(s):02d},{round(s % 1 * 1000):03d}"  # noqa: E731
        blocks.append(f"{number}\n{stamp(start)} --> {stamp(end)}\n{text}\n")
    path.write_text("\n".join(blocks))
    return path


def rows_of(folder: Path) -> list[dict]:
    with (folder / "cues.csv").open() as handle:
        return list(csv.DictReader(handle))


def test_every_frame_of_each_cue_is_in_front_of_the_truth_by_the_margin(clip, tmp_path: Path) -> None:
    folder, generated, pairs, margins = clip
    subs = write_srt(
        tmp_path / "film.srt",
        [(0.5, 1.0, "A block crosses me"), (1.6, 1.9, "Behind the screen"), (2.5, 3.2, "Across the cut")],
    )
    result = place_subtitles(generated.path, subs, tmp_path / "out", cache_root=folder / "cache")
    assert [(p.cue.number, p.part) for p in result.placed] == [(1, 1), (2, 1), (3, 1), (3, 2)]
    for item in result.placed:
        box = item.box.px(EYE_W, EYE_H)
        depth = float(item.disparity_pct[0])
        assert np.all(item.disparity_pct == depth)  # one depth per cue part
        truths = [truth_in_box(pairs, margins, int(f), box) for f in item.frames]
        assert min(depth - t for t in truths) >= MARGIN - TOLERANCE_PCT, (item.cue.number, depth, max(truths))
        if item.cue.number < 3:  # cues 1 and 2 have no close neighbour: exactly the margin in front
            assert depth - max(truths) == pytest.approx(MARGIN, abs=TOLERANCE_PCT)
    crossing = result.placed[0]
    truths = [truth_in_box(pairs, margins, int(f), crossing.box.px(EYE_W, EYE_H)) for f in crossing.frames]
    assert min(truths) < 0 < 12 * 100 / EYE_W - 0.2 < max(truths)  # the block is in the box on some frames only
    assert sum(t > 0 for t in truths) <= 4  # frames 20-23: not one of them sampled by the analysis (0, 12, 24)
    behind = result.placed[1]
    assert float(behind.disparity_pct[0]) == pytest.approx(-9 * 100 / EYE_W + MARGIN, abs=TOLERANCE_PCT)
    assert behind.verdict == "ok"
    split = result.placed[2:]
    assert all("split at the cut at frame 66" in p.reasons[0] for p in split)
    assert split[1].verdict == "warn" and any("ZDP shift" in r for r in split[1].reasons)  # the slope: past budget
    assert float(split[1].disparity_pct[0]) > result.analysis.limits.front_max_pct
    rows = rows_of(tmp_path / "out")
    assert [r["cue"] + "." + r["part"] for r in rows] == ["1.1", "2.1", "3.1", "3.2"]
    assert float(rows[1]["disparity_px"]) == pytest.approx(float(rows[1]["disparity_pct"]) * EYE_W / 100, abs=0.01)
    for name in ("subtitles.ttml", "subtitles_dcdm.xml", "subtitles.ofs", "cues.csv", "report/index.html"):
        assert (tmp_path / "out" / name).is_file()
    page = (tmp_path / "out" / "report" / "index.html").read_text()
    assert '"subtitles":[{"cue":1' in page
    import opentimelineio as otio

    timeline = otio.adapters.read_from_file(str(tmp_path / "out" / "report" / "shots.otio"))
    assert [m.name for m in timeline.tracks.markers][:2] == ["cue 1: A block crosses me", "cue 2: Behind the screen"]


def test_move_cues_puts_a_cue_at_the_top_where_the_picture_fits_the_budget(clip, tmp_path: Path) -> None:
    folder, generated, pairs, _ = clip
    subs = write_srt(tmp_path / "slope.srt", [(3.0, 3.6, "On the floor")])
    result = place_subtitles(generated.path, subs, tmp_path / "out", cache_root=folder / "cache", move_cues=True)
    (item,) = result.placed
    assert item.box.y < 0.2 and "moved to the top" in item.reasons[0]
    top_truth = truth_in_box(pairs, None, int(item.frames[0]), item.box.px(EYE_W, EYE_H))
    assert float(item.disparity_pct[0]) == pytest.approx(top_truth + MARGIN, abs=TOLERANCE_PCT)
    assert float(item.disparity_pct[0]) <= result.analysis.limits.front_max_pct and item.verdict == "ok"


def test_depth_that_exists_is_checked_for_conflicts_budget_and_jumps(clip, tmp_path: Path) -> None:
    folder, generated, _, _ = clip
    ttml = tmp_path / "given.ttml"
    ttml.write_text(
        '<tt xmlns="http://www.w3.org/ns/ttml" xmlns:tts="http://www.w3.org/ns/ttml#styling" xml:lang="en">'
        '<head><layout><region xml:id="a" tts:origin="30% 80%" tts:extent="40% 15%" tts:displayAlign="after" '
        'tts:disparity="0%"/><region xml:id="b" tts:origin="30% 80%" tts:extent="40% 15%" tts:displayAlign="after" '
        'tts:disparity="-2.5%"/></layout></head><body><div>'
        '<p region="a" begin="0.1s" end="1.2s">at the screen while the block comes in front</p>'
        '<p region="b" begin="1.3s" end="2.1s">far in front of a scene behind the screen</p>'
        "</div></body></tt>"
    )
    result = place_subtitles(generated.path, ttml, tmp_path / "out", cache_root=folder / "cache")
    assert result.checked
    first, second = result.placed
    assert first.verdict == "fail" and "depth conflict" in first.reasons[0]
    assert first.margin_pct < -1.0  # the block comes 12 px (1.9 %W) in front of a cue at the screen plane
    assert second.verdict == "warn"
    reasons = " ".join(second.reasons)
    assert "in front of the budget's front limit" in reasons and "depth jump of +2.50 %W from cue 1" in reasons
    rows = rows_of(tmp_path / "out")
    assert [r["verdict"] for r in rows] == ["fail", "warn"] and float(rows[1]["disparity_pct"]) == 2.5


@pytest.mark.slow  # a burn-in render, then a whole analysis
def test_burned_in_text_shows_the_cues_disparity_when_analysed_again(clip, tmp_path: Path) -> None:
    from comfortkit.analysis.settings import AnalysisSettings, create_matcher
    from comfortkit.disparity import SearchRange
    from comfortkit.io.open import open_stereo
    from comfortkit.subtitling.measure import measure_cues

    folder, generated, _, _ = clip
    subs = write_srt(tmp_path / "burn.srt", [(1.6, 2.2, "Burned in")])
    result = place_subtitles(
        generated.path, subs, tmp_path / "out", cache_root=folder / "cache", margin_pct=1.0, burn=True
    )
    burned = tmp_path / "out" / "film.subtitled.mp4"
    assert burned in result.written
    (item,) = result.placed
    cue_depth = float(item.disparity_pct[0])
    assert cue_depth == pytest.approx(-9 * 100 / EYE_W + 1.0, abs=TOLERANCE_PCT)
    source = open_stereo(burned, "auto", None, False)
    assert source.layout.name == "sbs" and source.info.frame_count == generated_frames(generated)
    matcher = create_matcher(AnalysisSettings())
    (measured,), _ = measure_cues(source, [item.cue], source.info.frame_count, matcher, SearchRange(-64, 64), 640)
    assert np.nanmedian(measured.front_pct) == pytest.approx(cue_depth, abs=TOLERANCE_PCT)  # the text, not the scene
    before = open_stereo(generated.path, "auto", None, False)
    (plain,), _ = measure_cues(before, [item.cue], before.info.frame_count, matcher, SearchRange(-64, 64), 640)
    assert np.nanmedian(plain.front_pct) == pytest.approx(-9 * 100 / EYE_W, abs=TOLERANCE_PCT)


def generated_frames(generated) -> int:
    return len(generated.truth)


@pytest.mark.slow  # a command run for each bad input
def test_bad_subtitle_input_is_one_sentence_and_writes_nothing(clip, tmp_path: Path) -> None:
    folder, generated, _, _ = clip
    cases = {
        "broken.srt": ("1\n00:00:01,000 --> 00:00:02,000\nok\n\n2\n00:00:03,000 --> 00:00:0x,000\nbad\n", ["line 6"]),
        "notxml.ttml": ("<tt><body><p>unclosed", ["not well-formed XML"]),
        "late.srt": ("1\n00:00:09,000 --> 00:00:10,000\nafter the end\n", ["Cue 1", "after the film's end"]),
    }
    for name, (text, words) in cases.items():
        (tmp_path / name).write_text(text)
        out = tmp_path / f"out-{name}"
        result = comfort("subtitles", generated.path, tmp_path / name, "-o", out, cache=folder / "cache")
        assert_one_sentence(result, *words, before_decoding=True)
        assert not out.exists()


def test_reposition_moves_the_cues_depth_with_the_shift_it_applies(clip, tmp_path: Path) -> None:
    from comfortkit import reposition

    folder, generated, _, _ = clip
    ttml = tmp_path / "given.ttml"
    ttml.write_text(
        '<tt xmlns="http://www.w3.org/ns/ttml" xmlns:tts="http://www.w3.org/ns/ttml#styling" xml:lang="en">'
        '<head><layout><region xml:id="a" tts:origin="30% 80%" tts:extent="40% 15%" tts:disparity="-0.8%"/>'
        '</layout></head><body><div><p region="a" begin="0.5s" end="1.0s">one</p>'
        '<p region="a" begin="3.0s" end="3.5s">two</p></div></body></tt>'
    )
    result = reposition(
        generated.path, "tv-sky", tmp_path / "out", dry_run=True, subtitle_file=ttml, cache_root=folder / "cache"
    )
    plan = result.plan.trajectory
    with (tmp_path / "out" / "zdp.csv").open() as handle:
        shift_pct = {int(r["frame"]): float(r["zdp_shift_pct"]) for r in csv.DictReader(handle)}
    assert len(result.plan.cues) == 2
    for cue in result.plan.cues:
        expected = [0.8 - shift_pct[int(f)] for f in cue.frames]  # d_new = d_old - Δ (no crop: s = 1)
        assert cue.disparity_pct == pytest.approx(expected, abs=1e-4)  # zdp.csv: 4 decimals
    assert np.ptp(plan.shift_px) > 1  # the shots are shifted differently: the cues moved apart
    rows = rows_of(tmp_path / "out")
    assert float(rows[1]["disparity_pct"]) == pytest.approx(max(result.plan.cues[1].disparity_pct), abs=1e-3)
    assert rows[0]["scene_front_pct"] == "" and "moved with the ZDP shift" in rows[0]["reasons"]
    assert (tmp_path / "out" / "subtitles_dcdm.xml").is_file() and (tmp_path / "out" / "subtitles.ttml").is_file()


def test_the_report_draws_a_subtitle_lane_in_chromium(clip, tmp_path: Path) -> None:
    from browser import chromium, open_page, why_no_chromium

    if why_no_chromium():
        pytest.skip(why_no_chromium())
    folder, generated, _, _ = clip
    subs = write_srt(tmp_path / "lane.srt", [(0.5, 1.0, "One"), (2.5, 3.2, "Across the cut")])
    place_subtitles(generated.path, subs, tmp_path / "out", cache_root=folder / "cache")
    driver = chromium()
    try:
        open_page(driver, tmp_path / "out" / "report" / "index.html")
        bars = driver.execute_script("return document.querySelectorAll('#depth path.cue').length")
        lane = driver.execute_script(
            "return [...document.querySelectorAll('#depth path.cue-lane title')].map(t => t.textContent)"
        )
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    finally:
        driver.quit()
    assert bars == 3 and len(lane) == 3  # cue 2 is split at the cut
    assert lane[0].startswith("cue 1: One (") and "split at the cut" in lane[2]
    assert not errors


def test_the_command_checks_a_3d_plane_file_against_the_picture(clip, tmp_path: Path) -> None:
    from comfortkit.subtitling.ofs import ofs_bytes

    folder, generated, _, _ = clip
    subs = write_srt(tmp_path / "film.srt", [(0.5, 1.0, "A block crosses me"), (1.6, 1.9, "Behind")])
    plane = np.full(len(generated.truth), np.nan)
    plane[12:24], plane[39:46] = 0.0, -0.5  # the block (+1.9 %W) comes in front of the first; -0.5 is fine
    (tmp_path / "plane.ofs").write_bytes(ofs_bytes(plane, FPS))
    result = comfort(
        "subtitles",
        generated.path,
        subs,
        "--depth",
        tmp_path / "plane.ofs",
        "-o",
        tmp_path / "out",
        cache=folder / "cache",
    )
    assert result.returncode == 0, result.stderr
    assert "checking the depth they carry" in result.stdout + result.stderr
    rows = rows_of(tmp_path / "out")
    assert [r["verdict"] for r in rows] == ["fail", "ok"]
    assert "depth conflict" in rows[0]["reasons"]
    assert float(rows[1]["disparity_pct"]) == pytest.approx(-4 * 2 / 19.2, abs=1e-3)  # 4 px per eye of 1920
    assert "cue 1.1: depth conflict" in result.stdout
