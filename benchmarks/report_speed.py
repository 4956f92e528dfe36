"""How fast report/index.html opens and sorts in headless Chromium, for a film of many shots.

Builds a clip of N short shots (the shipped pairs in turn, each at its own ZDP shift, cut list
given), analyses it (one analysed frame per shot) and writes its report/index.html, then loads the page
from disk several times and measures: the navigation's load event, the page's own script time
(``body[data-render-ms]``) and a sort of the shot table by p99 (two clicks: descending, ascending).

    python benchmarks/report_speed.py --shots 200 [--shots 2000]

Results: benchmarks/results/report_speed.md and .json (with the machine and its load).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from browser import chromium, why_no_chromium  # noqa: E402

from comfortkit.analysis.run import analyze  # noqa: E402
from comfortkit.analysis.settings import AnalysisSettings  # noqa: E402
from comfortkit.groundtruth.synth import ShotSpec, generate_clip  # noqa: E402
from comfortkit.report.html import write_html_report  # noqa: E402

PAIRS = ("tsukuba", "venus", "teddy")
FRAMES_PER_SHOT = 4
FPS = 24.0


def build(folder: Path, shots: int) -> Path:
    """The film, analysed (one analysed frame per shot) and its page written, as ``comfort analyze`` does
    (the PNG shot sheets, which the page does not use, are left out to keep the run short)."""
    specs = [ShotSpec(PAIRS[i % 3], FRAMES_PER_SHOT, float(i % 17)) for i in range(shots)]
    clip = generate_clip(
        folder / f"film_{shots}.mp4", specs, eye_width_px=320, eye_height_px=180, fps=FPS, timecode="01:00:00:00"
    )
    cuts = folder / "cuts.txt"
    cuts.write_text("\n".join(map(str, clip.cut_frames)) + "\n")
    settings = AnalysisSettings(
        analysis_fps=FPS / FRAMES_PER_SHOT, matching_width_px=320, cuts_file=cuts, cache_root=folder / "cache"
    )
    return write_html_report(analyze(clip.path, settings), folder / "report")[0]


SORT_MS = """
const th = document.querySelector("th[data-key='disp_p99_pct']"), t = performance.now();
th.click(); th.click();
document.querySelector('#shot-table tbody').offsetHeight;  // force layout
return performance.now() - t;
"""


def measure(page: Path, repeats: int) -> dict:
    driver = chromium()
    try:
        load, script, sort = [], [], []
        for _ in range(repeats):
            driver.get(page.as_uri())
            load.append(driver.execute_script("return performance.getEntriesByType('navigation')[0].loadEventEnd"))
            script.append(float(driver.execute_script("return document.body.dataset.renderMs")))
            sort.append(driver.execute_script(SORT_MS))
        rows = driver.execute_script("return document.querySelectorAll('#shot-table tbody tr').length")
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
    finally:
        driver.quit()
    return {
        "rows": rows,
        "load_ms": load,
        "script_ms": script,
        "sort_twice_ms": sort,
        "console_errors": len(errors),
        "page_bytes": page.stat().st_size,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shots", type=int, action="append", help="shots in the film (repeatable; default 200)")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    reason = why_no_chromium()
    if reason:
        sys.exit(f"cannot measure: {reason}")
    results = []
    for shots in args.shots or [200]:
        with tempfile.TemporaryDirectory(prefix="report_speed_") as folder:
            page = build(Path(folder), shots)
            results.append({"shots": shots, **measure(page, args.repeats)})
    load = Path("/proc/loadavg").read_text().split()[:3] if Path("/proc/loadavg").exists() else []
    chromium_version = subprocess.run(["chromium", "--version"], capture_output=True, text=True).stdout.strip()
    record = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "loadavg_after": load,
        "chromium": chromium_version,
        "results": results,
    }
    out = ROOT / "benchmarks" / "results"
    (out / "report_speed.json").write_text(json.dumps(record, indent=2) + "\n")
    lines = [
        "# report/index.html in headless Chromium",
        "",
        f"{record['machine']}, {chromium_version}, load average after the run {' '.join(load)} (shared machine).",
        "Median of the repeats (min–max); load = navigation's load event, script = the page's own JS, "
        "sort = two clicks on p99.",
        "",
        "| shots | page size | load (ms) | script (ms) | sort twice (ms) | console errors |",
        "|---|---|---|---|---|---|",
    ]
    span = lambda v: f"{statistics.median(v):.0f} ({min(v):.0f}–{max(v):.0f})"  # noqa: E731
    for r in results:
        lines.append(
            f"| {r['shots']} | {r['page_bytes'] / 1e6:.2f} MB | {span(r['load_ms'])} | {span(r['script_ms'])} | "
            f"{span(r['sort_twice_ms'])} | {r['console_errors']} |"
        )
    (out / "report_speed.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
