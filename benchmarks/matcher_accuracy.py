"""Accuracy and speed of every registered matcher under the ZDPShift protocol (docs/science.md §4).

Motorcycle (scikit-image) and the three shared Middlebury pairs at 960 px, Δ from -96 to +96 px
(the paper's -16 .. +32 included), each call timed as the fastest of 3, plus temporal EPE on
12-frame clips rendered from each pair. Writes
benchmarks/results/matchers.{md,json,png}. Run from the repository root:

    python benchmarks/matcher_accuracy.py            # every registered matcher that needs no option
    python benchmarks/matcher_accuracy.py c2f dis    # some of them

The same table for any pairs comes from `comfort bench` (see the command in the output).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from comfortkit.constants import PAPER_DELTAS_PX
from comfortkit.groundtruth.zdpshift import (
    WIDE_DELTAS_PX,
    buildable_matchers,
    builtin_pair,
    markdown,
    plot_epe,
    run_bench,
    write_json,
)
from comfortkit.io.pairs import load_shared_pairs
from comfortkit.matchers import DEFAULT_MATCHER
from comfortkit.runtime.writing import write_text_atomic

RESULTS = Path(__file__).resolve().parent / "results"
SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "pairs"
CLIP_FRAMES = 12
COMMAND = (
    "comfort bench --builtin motorcycle --shared-pairs --deltas-px wide --repeats 3 --clip-frames 12 "
    "--json FILE --out DIR"
)
TARGETS = {"epe_px": 0.9, "spread_px": 0.1, "seconds": 0.1}
"""Issue 4's targets for the default matcher on motorcycle at 960 px over the paper's Δ."""


def target_check(report, matcher: str) -> str:
    """The issue-4 targets against what ``matcher`` measured on motorcycle at the paper's Δ."""
    rows = [report.find(matcher, "motorcycle", d) for d in PAPER_DELTAS_PX]
    epe = [r.epe_px for r in rows]
    seconds = float(np.median([r.seconds for r in rows]))
    cpu_seconds = float(np.median([r.cpu_seconds for r in rows]))
    checks = [
        (
            "EPE at every Δ ∈ {-16..32}",
            f"≤ {TARGETS['epe_px']} px",
            f"{max(epe):.2f} px",
            max(epe) <= TARGETS["epe_px"],
        ),
        (
            "flat: max − min over Δ",
            f"≤ {TARGETS['spread_px']} px",
            f"{max(epe) - min(epe):.3f} px",
            max(epe) - min(epe) <= TARGETS["spread_px"],
        ),
        (
            "wall time per pair (median over Δ of the fastest of 3)",
            f"≤ {TARGETS['seconds']} s",
            f"{seconds:.3f} s",
            seconds <= TARGETS["seconds"],
        ),
    ]
    lines = [
        f"Targets for `{matcher}` on motorcycle at 960 px (non-occluded pixels):",
        "",
        "| target | limit | measured | met |",
        "|---|---|---|---|",
    ]
    lines += [f"| {name} | {limit} | {value} | {'yes' if ok else 'NO'} |" for name, limit, value, ok in checks]
    lines += [
        "",
        f"CPU time of the same calls, both threads together: {cpu_seconds:.3f} s (not a target: what the two "
        "cores spend, for comparing with other loads such as video decode).",
    ]
    return "\n".join(lines) + "\n"


def main(matchers: list[str]) -> None:
    pairs = [builtin_pair("motorcycle")] + (
        load_shared_pairs(SHARED) if SHARED.is_dir() else [builtin_pair(n) for n in ("tsukuba", "venus", "teddy")]
    )
    start = time.perf_counter()
    report = run_bench(pairs, matchers, 960, WIDE_DELTAS_PX, repeats=3, clip_frames=CLIP_FRAMES, progress=print)
    took = time.perf_counter() - start
    text = "\n".join(
        [
            "# Matcher accuracy and speed (ZDPShift protocol)",
            "",
            f"Reproduce: `python benchmarks/matcher_accuracy.py`, or the same table as `{COMMAND}`; "
            f"this run took {took:.0f} s.",
            "",
            markdown(report),
            target_check(report, DEFAULT_MATCHER) if DEFAULT_MATCHER in matchers else "",
        ]
    )
    RESULTS.mkdir(parents=True, exist_ok=True)
    write_text_atomic(RESULTS / "matchers.md", text)
    write_json(report, RESULTS / "matchers.json")
    plot_epe(report, RESULTS / "matchers.png")
    print(text)


if __name__ == "__main__":
    main(sys.argv[1:] or buildable_matchers()[0])
