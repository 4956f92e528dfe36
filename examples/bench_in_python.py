"""Score signed matchers on the shipped Middlebury pairs at several zero-disparity-plane shifts Δ, from Python.

    python examples/bench_in_python.py [--matcher c2f --matcher sgbm] [--width-px 960] [--pair tsukuba]

The ZDPShift protocol of `comfort bench` (Δ stated at the paper's 960 px, scaled to --width-px):
prints the end-point error (px) per matcher, pair and Δ, and the share of behind-screen pixels misjudged.
"""

import argparse

import comfortkit

parser = argparse.ArgumentParser()
parser.add_argument(
    "--matcher", action="append", help=f"matcher (repeatable; default {comfortkit.matchers.DEFAULT_MATCHER})"
)
parser.add_argument("--width-px", type=int, default=960, help="bench width in px")
parser.add_argument("--pair", action="append", help="shipped pair: tsukuba, venus or teddy (repeatable; default all)")
args = parser.parse_args()

matchers = args.matcher or [comfortkit.matchers.DEFAULT_MATCHER]
for name in matchers:
    print(f"{name}: {comfortkit.matchers.MATCHERS[name].description}")
pairs = [comfortkit.synth.shipped_pair(name) for name in args.pair or ["tsukuba", "venus", "teddy"]]
report = comfortkit.bench.run_bench(pairs, matchers, width_px=args.width_px)
for result in report.results:
    print(
        f"{result.matcher:8s} {result.pair:8s} Δ {result.delta_px:+4d} px: EPE {result.epe_px:.2f} px, "
        f"behind misjudged {result.behind_error_pct:.1f} %, {result.seconds:.2f} s"
    )
