"""report/index.html in a real browser: headless Chromium loads it from disk; rows, sorting, filters, hover, console,
pixels.
"""

from __future__ import annotations

import re

import cv2
import numpy as np
import pytest
from browser import chromium, open_page, why_no_chromium
from conftest import comfort
from test_cli_analyze import rows

from comfortkit.groundtruth.synth import ShotSpec, generate_clip

NO_CHROMIUM = why_no_chromium()
needs_chromium = pytest.mark.skipif(NO_CHROMIUM is not None, reason=NO_CHROMIUM or "")

MIXED_SHOTS = [
    ShotSpec(pair, 6, shift)
    for pair, shift in [
        ("tsukuba", 9.0),
        ("venus", 8.0),
        ("teddy", 10.0),
        ("tsukuba", 9.5),
        ("venus", 8.5),
        ("teddy", 0.0),
        ("venus", 14.0),
        ("tsukuba", 7.0),
    ]
]
"""Eight short shots at a 320-px eye width: some within Sky's limits but for window violations (warn), some far outside
(fail).
"""


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("html")
    clip = generate_clip(folder / "mixed.mp4", MIXED_SHOTS, eye_width_px=320, eye_height_px=180, timecode="01:00:00:00")
    cuts = folder / "cuts.txt"
    cuts.write_text("\n".join(map(str, clip.cut_frames)) + "\n")
    out = folder / "out"
    result = comfort(
        "analyze",
        str(clip.path),
        "-o",
        str(out),
        "--cuts",
        str(cuts),
        "--analysis-fps",
        "8",
        "--width",
        "320",
        cache=folder / "cache",
    )
    assert result.returncode == 0, result.stderr
    return clip, cuts, out


@pytest.fixture(scope="module")
def browser():
    if NO_CHROMIUM:
        pytest.skip(NO_CHROMIUM)
    driver = chromium()
    yield driver
    driver.quit()


def shown_shots(driver) -> list[int]:
    return driver.execute_script(
        "return [...document.querySelectorAll('#shot-table tbody tr')]"
        ".filter(r => !r.hidden).map(r => +r.dataset.shot);"
    )


def test_the_page_is_self_contained(analysed):
    _, _, out = analysed
    html = (out / "report" / "index.html").read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html), "the page must not reach the network"
    assert "<script src" not in html and "<link" not in html
    shots = rows(out / "shots.csv")
    for shot in shots:  # every thumbnail the page names lies beside it
        assert (out / "report" / "thumbs" / f"shot_{int(shot['shot']):03d}.jpg").is_file()
        assert (out / "report" / "thumbs" / f"shot_{int(shot['shot']):03d}_disparity.jpg").is_file()


@needs_chromium
def test_table_sorts_filters_and_the_chart_answers(analysed, browser):
    _, _, out = analysed
    shots = rows(out / "shots.csv")
    load_ms = open_page(browser, out / "report" / "index.html")
    print(f"index.html of {len(shots)} shots loaded in {load_ms:.0f} ms")
    numbers = [int(s["shot"]) for s in shots]
    assert shown_shots(browser) == numbers  # one row per shot, in shot order
    assert browser.execute_script("return document.querySelectorAll('.card').length") == len(shots)
    first_tc = browser.execute_script("return document.querySelector('#shot-table tbody tr').children[2].textContent")
    assert first_tc == shots[0]["start_timecode"] == "01:00:00:00"

    p99 = {int(s["shot"]): float(s["disp_p99_pct"]) for s in shots}
    browser.find_element("css selector", "th[data-key='disp_p99_pct']").click()
    descending = sorted(numbers, key=lambda n: (-p99[n], n))
    assert shown_shots(browser) == descending != numbers
    browser.find_element("css selector", "th[data-key='disp_p99_pct']").click()
    assert shown_shots(browser) == sorted(numbers, key=lambda n: (p99[n], -n))

    verdict = browser.find_element("id", "filter-verdict")
    from selenium.webdriver.support.ui import Select

    Select(verdict).select_by_value("warn")
    warned = [int(s["shot"]) for s in shots if s["verdict"] == "warn"]
    assert 0 < len(warned) < len(shots)
    assert sorted(shown_shots(browser)) == warned
    Select(verdict).select_by_value("")
    browser.find_element("id", "filter-reason").send_keys("behind")
    assert sorted(shown_shots(browser)) == [int(s["shot"]) for s in shots if "behind" in s["reasons"]]
    browser.find_element("id", "filter-reason").clear()
    browser.execute_script("document.getElementById('filter-reason').dispatchEvent(new Event('input'))")
    browser.find_element("css selector", "input[data-filter='disp_p99_pct']").send_keys(">1")
    assert sorted(shown_shots(browser)) == sorted(n for n in numbers if p99[n] > 1)

    from selenium.webdriver.common.action_chains import ActionChains

    depth = browser.find_element("id", "depth")
    browser.execute_script("arguments[0].scrollIntoView({block: 'center'})", depth)
    ActionChains(browser).move_to_element_with_offset(depth, 0, 0).perform()  # the middle of the clip
    tip = browser.find_element("id", "tip")
    assert tip.is_displayed() and re.search(
        r"frame \d+ · 01:00:\d\d:\d\d .*p1 .*%W \(.*°\).*p99", tip.text.replace("\n", " ")
    )
    ActionChains(browser).click().perform()
    assert re.fullmatch(r"#shot-\d+", browser.execute_script("return location.hash"))

    errors = [entry for entry in browser.get_log("browser") if entry["level"] in ("SEVERE", "ERROR")]
    assert not errors, errors
    image = cv2.imdecode(np.frombuffer(browser.get_screenshot_as_png(), np.uint8), cv2.IMREAD_COLOR)
    colours = np.unique(image.reshape(-1, 3) // 16, axis=0)
    assert image.std() > 20 and len(colours) > 100, "the screenshot is blank"


@pytest.mark.slow  # a whole reposition, then Chromium
@needs_chromium
def test_reposition_page_shows_the_shift_and_before_after(analysed, browser, tmp_path):
    clip, cuts, _ = analysed
    out = tmp_path / "repo"
    result = comfort(
        "reposition",
        str(clip.path),
        "--dry-run",
        "-o",
        str(out),
        "--cuts",
        str(cuts),
        "--analysis-fps",
        "8",
        "--width",
        "320",
        cache=tmp_path / "cache",
    )
    assert result.returncode == 0, result.stderr
    open_page(browser, out / "report" / "index.html")
    shots = rows(out / "report" / "zdp_shots.csv")
    assert len(shown_shots(browser)) == len(shots)
    assert browser.execute_script("return document.querySelector('#shift path.shift').getAttribute('d').length") > 10
    card = browser.find_element("id", "shot-1").text
    after = float(shots[0]["disp_p99_pct_after"])
    assert "after" in card and f"{after:+.2f}" in card
    assert not [e for e in browser.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
