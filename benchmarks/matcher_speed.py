"""Time per 960-px frame of every registered matcher, measured when the machine is idle.

`matcher_accuracy.py` times each call too, but on a shared machine other processes inflate
wall times. This script waits (up to ``--wait-s``) until the 1-minute load average is below 1,
then times each matcher on motorcycle at 960x648 (Δ = 0, the bench's search range [-128, 384] px)
as the fastest and the median of 15 calls. Writes benchmarks/results/matchers.speed.md.

    python benchmarks/matcher_speed.py [--wait-s 1800] [NAME ...]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from comfortkit.constants import SEARCH_RANGE_PX
from comfortkit.disparity import SearchRange
from comfortkit.groundtruth.zdpshift import buildable_matchers, builtin_pair, load_average, machine_description
from comfortkit.io.pairs import resize_pair
from comfortkit.matchers import DEFAULT_MATCHER, create
from comfortkit.runtime.writing import write_text_atomic

RESULTS = Path(__file__).resolve().parent / "results"
CALLS = 15


def wait_for_idle(limit_s: float) -> bool:
    """True once the 1-minute load average drops below 1; False if ``limit_s`` passes first."""
    deadline = time.monotonic() + limit_s
    while os.getloadavg()[0] >= 1.0:
        if time.monotonic() > deadline:
            return False
        time.sleep(10)
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("matchers", nargs="*")
    parser.add_argument("--wait-s", type=float, default=1800)
    args = parser.parse_args()
    pair = resize_pair(builtin_pair("motorcycle"), 960)
    search = SearchRange(*SEARCH_RANGE_PX)
    idle = wait_for_idle(args.wait_s)
    load_at_start = load_average()
    lines = ["| matcher | fastest s/frame | median s/frame | CPU s/frame (fastest, all threads) |", "|---|---|---|---|"]
    for name in args.matchers or buildable_matchers()[0]:
        matcher = create(name)
        matcher.match(pair.left, pair.right, search)  # warm-up: allocations, OpenCV thread pool
        wall, cpu = [], []
        for _ in range(CALLS):
            start, start_cpu = time.perf_counter(), time.process_time()
            matcher.match(pair.left, pair.right, search)
            wall.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)
        lines.append(
            f"| {name}{' (default)' if name == DEFAULT_MATCHER else ''} | {min(wall):.3f} | "
            f"{float(np.median(wall)):.3f} | {min(cpu):.3f} |"
        )
    header = [
        "# Matcher speed per 960x648 frame (motorcycle, Δ = 0)",
        "",
        f"Machine: {machine_description()}; load average {load_at_start} at the start, {load_average()} at the end"
        f"{'' if idle else ' (never idle within the wait: wall times are inflated by other processes)'}. "
        f"{CALLS} calls each after one warm-up. Reproduce: `python benchmarks/matcher_speed.py`.",
        "",
    ]
    text = "\n".join(header + lines) + "\n"
    write_text_atomic(RESULTS / "matchers.speed.md", text)
    print(text)


if __name__ == "__main__":
    main()
