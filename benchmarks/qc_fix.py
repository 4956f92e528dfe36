"""`comfort reposition --recipe qc-fix` on validation-matrix shots with each defect, re-analysed.

    python benchmarks/qc_fix.py [--size 960x540] [--out benchmarks/results]

Shots (comfortkit/validation.py) of four textured scenes under the issue's camera (pan 6 px a
frame and a 6 px sine tilt of 24 frames at 1080p, scaled to --size), each clean or with one defect
at twice its limit (vertical, roll, scale, gain, swapped eyes, a 2-frame delay), are rendered into
one clip, repositioned with the qc-fix recipe as a user would (the CLI, cuts given) and the output
analysed again. Writes qc_fix.md: per shot, the measure before and after, what the plan corrected,
and whether a defect stayed or one was added (an eye shifted in time where there was no delay, a
verdict the input did not have).
"""

from __future__ import annotations

import argparse
import csv
import math
import platform
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.groundtruth import qc_matrix as validation
from comfortkit.groundtruth.synth import ShotSpec, generate_clip

SCENES = ("teddy", "motorcycle", "venus", "tsukuba")
DEFECTS = ("clean", "vertical", "roll", "scale", "gain", "swapped", "delay")
FRAMES = 48


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="960x540", help="eye width x height, px (default 960x540)")
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    pairs = validation.scenes(None)
    cases = [
        validation.Case(scene, "pan+tilt", defect, 4.0 if defect == "delay" else 2.0, 16)
        for scene in SCENES
        for defect in DEFECTS
    ]
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(temporary)
        specs = [
            ShotSpec(
                c.scene,
                FRAMES,
                validation.zero_parallax_shift(pairs[c.scene], width),
                pan=validation.camera(c.motion, width, height, seed=k),
                defects=c.defects(width, height),
            )
            for k, c in enumerate(cases)
        ]
        clip = generate_clip(
            folder / "defects.mp4",
            specs,
            eye_width_px=width,
            eye_height_px=height,
            pairs=pairs,
            grain_sigma=validation.GRAIN_SIGMA,
            disocclusion="mirror",
        )
        cuts = folder / "cuts.txt"
        cuts.write_text("".join(f"{c}\n" for c in clip.cut_frames))
        settings = AnalysisSettings(layout="hsbs", cut_frames=tuple(clip.cut_frames), cache_root=folder / "cache")
        before = analyze(clip.path, settings)
        command = [
            sys.executable, "-m", "comfortkit", "reposition", str(clip.path), "--recipe", "qc-fix", "--layout", "hsbs",
            "--cuts", str(cuts), "--out", str(folder / "fixed"), "--cache-dir", str(folder / "cache"),
            "--anaglyph", "none",
        ]  # fmt: skip
        subprocess.run(command, check=True, capture_output=True, text=True)
        with open(folder / "fixed" / "report" / "zdp_shots.csv", newline="") as handle:
            planned = list(csv.DictReader(handle))
        after = analyze(next((folder / "fixed").glob("*.sbs.mp4")), settings)
    rows = [
        _row(case, b_score, b_qc, plan, a_score, a_qc, height)
        for case, b_score, b_qc, plan, a_score, a_qc in zip(
            cases, before.shots, before.qc_shots, planned, after.shots, after.qc_shots, strict=True
        )
    ]
    seconds = time.perf_counter() - started
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "qc_fix.md").write_text(_report(rows, width, height, seconds))
    print(f"wrote {args.out / 'qc_fix.md'} ({len(rows)} shots, {seconds:.0f} s)")


MEASURE_OF = {
    "clean": "delay",
    "vertical": "vertical",
    "roll": "roll",
    "scale": "scale",
    "gain": "luma",
    "delay": "delay",
}
"""The value shown per defect (a clean shot: its delay, which must stay unshifted)."""


def _row(case, b_score, b_qc, plan, a_score, a_qc, height) -> dict:
    before = validation.shot_result(case, b_score, b_qc, height)
    after = validation.shot_result(case, a_score, a_qc, height)
    name = MEASURE_OF.get(case.defect)
    value = (
        (lambda r: r.values[name])
        if name
        else (lambda r: r.values["swapped"] if case.defect == "swapped" else math.nan)
    )
    qc_before, qc_after = set(before.flagged), set(after.flagged)
    shifted = int(plan["delay_frames"] or 0)
    return {
        "case": case,
        "before": value(before),
        "after": value(after),
        "flagged_before": sorted(qc_before),
        "flagged_after": sorted(qc_after),
        "delay_frames": shifted,
        "swapped": plan["swapped"],
        "notes": plan["correction_notes"],
        "gone": not qc_after,
        "added": bool(qc_after - qc_before) or (shifted != 0 and case.defect != "delay"),
    }


def _report(rows, width, height, seconds) -> str:
    gone = sum(r["gone"] for r in rows)
    added = sum(r["added"] for r in rows)
    lines = [
        "# qc-fix on validation-matrix shots, re-analysed",
        "",
        f"{date.today().isoformat()}, {platform.machine()}, `python benchmarks/qc_fix.py --size {width}x{height}`: "
        f"{len(rows)} shots of {FRAMES} frames ({', '.join(SCENES)} x {', '.join(DEFECTS)}; each defect at twice its "
        f"limit, the delay 2 frames; camera pan + tilt; grain), `comfort reposition --recipe qc-fix`, the output "
        f"analysed again at default settings; {seconds / 60:.1f} min.",
        "",
        f"**No QC flag left after the fix: {gone} of {len(rows)} shots. Anything added (a flag the input did not "
        f"have, an eye shifted in time without a delay): {added} of {len(rows)}.**",
        "",
        "| scene | defect | measure before | flags before | planned | measure after | flags after | notes |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        c = r["case"]
        planned = ", ".join(
            p
            for p in (
                f"delay {r['delay_frames']:+d}" if r["delay_frames"] else "",
                "swap" if r["swapped"] == "True" else "",
            )
            if p
        )
        lines.append(
            f"| {c.scene} | {c.defect} | {_number(r['before'])} | {', '.join(r['flagged_before']) or '–'} | "
            f"{planned or '–'} | {_number(r['after'])} | {', '.join(r['flagged_after']) or '–'} | {r['notes'] or ''} |"
        )
    return "\n".join(lines) + "\n"


def _number(value: float) -> str:
    return "" if not math.isfinite(value) else f"{value:+.3f}"


if __name__ == "__main__":
    main()
