"""The QC validation matrix: detection, false alarms and errors of every between-the-eyes measure.

    python benchmarks/qc_accuracy.py [--quick] [--size 640x360] [--width 640] [--out benchmarks/results]

Renders shots with one known defect each (comfortkit/groundtruth/qc_matrix.py: every stereo pair reachable,
with ../shared/data/pairs beside the clone the Middlebury 2005 ones too, and three smooth pictures;
six camera motions; each defect at half its limit, at it and at twice it; swapped, identical and
frozen eyes; right-eye delays of 0.25-2 frames; clean shots of every scene x motion x bit rate;
film grain; two H.264 qualities), analyses them at default settings (cuts given) and writes
qc_accuracy.md (the tables) and qc_accuracy.csv (every shot: case, values, flags, notes) to --out.
--quick: the small matrix of tests/test_qc_validation.py. --width: the matching width (default: the analysis'
default); another width writes qc_accuracy_width<W>.md and .csv, so the default's tables stay.
"""

from __future__ import annotations

import argparse
import csv
import math
import platform
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

from comfortkit.constants import MATCHING_WIDTH_PX
from comfortkit.groundtruth import qc_matrix as validation

SHARED_PAIRS = Path(__file__).resolve().parents[2] / "shared" / "data" / "pairs"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the small matrix only")
    parser.add_argument("--timing", action="store_true", help="the eye-delay matrix only (pan + tilt, every scene)")
    parser.add_argument("--size", default="640x360", help="eye width x height, px (default 640x360)")
    parser.add_argument(
        "--width", type=int, default=MATCHING_WIDTH_PX, help=f"matching width, px (default {MATCHING_WIDTH_PX})"
    )
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    pairs = validation.scenes(SHARED_PAIRS if SHARED_PAIRS.is_dir() else None)
    matrix = (
        validation.small_matrix if args.quick else validation.timing_matrix if args.timing else validation.full_matrix
    )
    cases = matrix(pairs)
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        results = validation.run_cases(
            cases,
            pairs,
            Path(folder),
            width,
            height,
            matching_width_px=args.width,
            on_clip=lambda n, done, total: print(f"clip {n}: {done}/{total} shots", file=sys.stderr, flush=True),
        )
    seconds = time.perf_counter() - started
    args.out.mkdir(parents=True, exist_ok=True)
    name = "qc_accuracy" + ("_quick" if args.quick else f"_timing_{width}x{height}" if args.timing else "")
    flag = " --quick" if args.quick else " --timing" if args.timing else ""
    name += "" if args.width == MATCHING_WIDTH_PX else f"_width{args.width}"
    write_shots(results, args.out / f"{name}.csv")
    (args.out / f"{name}.md").write_text(report(results, pairs, width, height, seconds, flag, args.width))
    print(f"wrote {args.out / name}.md and .csv ({len(results)} shots, {seconds:.0f} s)")


def write_shots(results: list[validation.ShotResult], path: Path) -> None:
    names = [m.name for m in validation.MEASURES]
    with open(path, "w", newline="") as handle:
        out = csv.writer(handle)
        out.writerow(["scene", "motion", "defect", "magnitude_x_limit", "crf", *names, "flagged", "notes"])
        for r in results:
            c = r.case
            values = [_cell(r.values.get(n, math.nan)) for n in names]
            out.writerow(
                [c.scene, c.motion, c.defect, c.magnitude, c.crf, *values, ";".join(r.flagged), "; ".join(r.notes)]
            )


def _unmeasured_table(results, title: str, groups, group_of, heading: str | None = None) -> list[str]:
    """Markdown lines: per group of shots, the share where each value measure was not made."""
    measures = [m for m in validation.MEASURES if m.tolerance is not None]
    lines = ["", f"## Not measured, by {title} (value measures)", ""]
    lines += [
        f"| {heading or title} | " + " | ".join(m.name for m in measures) + " |",
        "|---|" + "---|" * len(measures),
    ]
    for group in groups:
        shots = [
            r for r in results if group_of(r.case) == group and r.case.defect not in ("identical", "frozen", "swapped")
        ]
        cells = [
            str(validation.Rate(sum(not math.isfinite(r.values[m.name]) for r in shots), len(shots))) for m in measures
        ]
        lines.append(f"| {group} | " + " | ".join(cells) + " |")
    return lines


def _cell(value: float) -> str:
    return "" if not math.isfinite(value) else f"{value:.4f}"


def report(results, pairs, width: int, height: int, seconds: float, flag: str, matching_width_px: int) -> str:
    table = validation.summarise(results)
    default_width = matching_width_px == MATCHING_WIDTH_PX
    width_flag = "" if default_width else f" --width {matching_width_px}"
    width_note = "" if default_width else f", matched at {matching_width_px} px"
    clean = sum(r.case.defect == "clean" for r in results)
    lines = [
        "# QC validation matrix" + {" --quick": " (small)", " --timing": " (eye delay under pan + tilt)"}.get(flag, ""),
        "",
        f"{date.today().isoformat()}, {platform.machine()} ({platform.processor() or 'cpu'}), "
        f"`python benchmarks/qc_accuracy.py{flag}{width_flag} --size {width}x{height}`: "
        f"{len(results)} shots ({clean} clean) of {validation.SHOT_FRAMES} frames, {width}x{height} per eye, "
        f"half-SBS H.264 at CRF {' and '.join(map(str, validation.CRFS))}, grain sigma {validation.GRAIN_SIGMA:g}, "
        f"analysed at default settings (cuts given{width_note}), in {seconds / 60:.1f} min.",
        "",
        f"Scenes ({len(pairs)}): {', '.join(pairs)}. Motions: {', '.join(validation.MOTIONS)}.",
        "",
        "A shot is *flagged* for a measure when one of its reasons (warn or fail) names it. Detection: flagged shots",
        "among those with the defect at that multiple of its limit (the delay: 0.25, 0.5, 1 and 2 frames against",
        'the 0.5-frame limit), of those where the measure was made ("not measured" ones apart, counted beside).',
        "False alarms: flagged shots among the clean ones, and among shots with a defect that is not this",
        "measure's. Error: |measured - true| where measured (swapped, identical and frozen shots apart); within:",
        "the share inside the tolerance.",
        "",
        "| measure | false alarms, clean | false alarms, other defects | detection at 0.5x / 1x / 2x the limit "
        "| not measured | median error | p95 error | within tolerance |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for measure in validation.MEASURES:
        row = table[measure.name]
        detection = (
            " / ".join(f"{m:g}x: {rate}" for m, rate in row["detection"].items()) if measure.judged else "not judged"
        )
        error = (
            (
                row["not_measured"],
                f"{row['error_median']:.3f}",
                f"{row['error_p95']:.3f}",
                f"{row['within_tolerance']} (±{row['tolerance']:g})",
            )
            if "tolerance" in row
            else ("", "", "", "")
        )
        false_alarms = (row["false_alarms_clean"], row["false_alarms_other"]) if measure.judged else ("–", "–")
        lines.append(
            f"| {measure.name} | {false_alarms[0]} | {false_alarms[1]} | {detection} | "
            + " | ".join(map(str, error))
            + " |"
        )
    lines += _unmeasured_table(results, "motion", validation.MOTIONS, lambda case: case.motion)
    lines += _unmeasured_table(results, "H.264 quality", validation.CRFS, lambda case: case.crf, "CRF")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
