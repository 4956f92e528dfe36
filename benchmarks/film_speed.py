"""Whole-command `comfort analyze` on a many-shot 1080p half-SBS film vs decoding it to RGB, in one run.

    python benchmarks/film_speed.py [--quick] [--out benchmarks/results]

Films (kept in benchmarks/.clips for reruns): a 9 s segment of four 2.25 s shots (teddy, motorcycle, venus,
tsukuba; rendered by comfortkit.synth, 1920x1080 half-SBS H.264) in two kinds, clean (no grain: most digital footage,
cheap to decode) and grainy (fresh film grain on every frame, ~10 Mbit/s, costly to decode), each repeated by stream
copy: 4 times for the short film (36 s, 16 shots) and 50 times for the long one (7.5 min, 200 shots; --quick: 10
times, 90 s, 40 shots). Timed on each film:
  decode only:   PyAV decode of every frame (threaded, as the pipeline decodes), no conversion;
  decode to RGB: the same, every frame converted to RGB (the baseline), timed just before and just after
                 the analyze command; the ratio is against their mean, so a drift of the machine's speed
                 while the film is analysed weighs on both sides alike;
  analyze:       `comfort analyze FILM` as a subprocess at default settings, empty cache (start-up,
                 analysis and every report file), with its peak RSS and its CPU time (wait4);
  rerun:         the same command again with the cache full: start-up + report alone, with its CPU time; the
                 analyze command's CPU and seconds beyond the rerun's are the decode pass's (how busy the
                 cores are while the film is decoded and measured);
  rerun, no sheets: the same with --sheets none: the report without the shot sheets;
  report alone:  in a fresh interpreter, the analysis read from the full cache, then every output file written as
                 the command writes them (report/outputs.py), timed: the report's share of the command;
  fixed sampling (short films): the analyze command with --sampling fixed (every due frame matched), empty
                 cache, with how many due frames the default (adaptive) held and how far its shots' p1/p99
                 moved against this run's.
Report seconds per shot = (rerun long - rerun short) / (shots long - shots short); the same without
sheets; and each shot sheet's cost = (rerun - rerun without sheets) / sheets drawn.
Targets: analyze <= 1.6x decode-to-RGB on the clean film and <= 1.25x on the grainy one; shot sheets <= 40 ms each;
the report alone <= 10 % of the clean long film's command; peak RSS of the long film within 10 % of the short one's.

    python benchmarks/film_speed.py --widths 960,640,480

instead measures the accuracy each matching width gives on tests/test_analyze_accuracy.py's
ground-truth clip (median |error| of p1/p99 per frame, %W) and its analysis time, and writes
benchmarks/results/matching_width.md.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

import av
from measuring import decode_seconds, load_average

HERE = Path(__file__).resolve().parent
SHOT_S = 2.25
FPS = 24.0
SHOTS = (("teddy", 45.0), ("motorcycle", 20.0), ("venus", 60.0), ("tsukuba", 40.0))
"""Pair and ZDP shift Δ (px at the 1920-px eye width) of the four shots of a segment."""


GRAIN_SIGMA = {"grainy": 3.0, "clean": 0.0}
"""The films' grain (8-bit levels): fresh on every frame, as film grain makes footage costly to code and decode;
none, as most digital footage decodes far faster."""


def segment(kind: str = "grainy") -> Path:
    """The 9 s four-shot segment of a kind (GRAIN_SIGMA), rendered once."""
    from comfortkit.groundtruth.synth import ShotSpec, generate_clip
    from comfortkit.io.pairs import motorcycle

    path = HERE / ".clips" / ("film_hsbs_1080p_9s.mp4" if kind == "grainy" else f"film_hsbs_1080p_9s_{kind}.mp4")
    if not path.exists():
        frames = int(SHOT_S * FPS)
        generate_clip(
            path,
            [ShotSpec(name, frames, shift) for name, shift in SHOTS],
            eye_width_px=1920,
            eye_height_px=1080,
            layout="hsbs",
            fps=FPS,
            crf=17,
            grain_sigma=GRAIN_SIGMA[kind],
            grain_seed=0,
            pairs={"motorcycle": motorcycle()},
        )
    return path


def repeated(source: Path, times: int) -> Path:
    """``source`` played ``times`` times in a row, by stream copy (every copy starts on its keyframe)."""
    path = source.with_name(f"{source.stem}_x{times}.mp4")
    if path.exists():
        return path
    temporary = path.with_suffix(".partial.mp4")
    with av.open(str(source)) as src, av.open(str(temporary), "w") as dst:
        stream = src.streams.video[0]
        out = dst.add_stream_from_template(stream)
        packets = [(bytes(p), p.pts, p.dts, p.duration, p.is_keyframe) for p in src.demux(stream) if p.dts is not None]
        step = max(pts for _, pts, _, _, _ in packets) + packets[-1][3]
        for copy in range(times):
            for data, pts, dts, duration, keyframe in packets:
                packet = av.Packet(data)
                packet.pts, packet.dts, packet.duration = pts + copy * step, dts + copy * step, duration
                packet.is_keyframe, packet.time_base, packet.stream = keyframe, stream.time_base, out
                dst.mux(packet)
    temporary.rename(path)
    return path


REPORT_ALONE = """
import sys, time
from pathlib import Path
from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.report.outputs import write_outputs
from comfortkit.report.plots import POOL_PRELOAD
from comfortkit.runtime.pools import process_pool, warm_forkserver
warm_forkserver(POOL_PRELOAD)
analysis = analyze(sys.argv[1], AnalysisSettings(cache_root=Path(sys.argv[2])))
with process_pool(1) as pool:
    pool.submit(int).result()  # the forkserver has its imports done, as the command's has by the end of a long film
start = time.perf_counter()
write_outputs(analysis, Path(sys.argv[3]))
print(time.perf_counter() - start)
"""
"""In a fresh interpreter: the film's analysis from a full cache (default settings, as the command's), the shot
sheets' forkserver warmed as the command warms it while a film is analysed, then the seconds that writing every
output file takes, as `comfort analyze` writes them."""


def report_seconds(film: Path, cache: Path, out: Path) -> float:
    """Seconds the whole report of ``film`` takes to write (tables, report folder, summary), its analysis cached."""
    _, _, output, _ = run_command([sys.executable, "-c", REPORT_ALONE, str(film), str(cache), str(out)])
    return float(output.split()[-1])


def run_command(arguments: list[str]) -> tuple[float, float, str, float]:
    """Wall seconds, peak RSS (MiB), stdout and CPU seconds (user + system, its child processes included) of one
    command."""
    start = time.perf_counter()
    process = subprocess.Popen(arguments, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    output = process.stdout.read()
    _, status, usage = os.wait4(process.pid, 0)
    seconds = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode not in (0, 3):
        raise SystemExit(f"{' '.join(arguments)} failed ({process.returncode}):\n{output}")
    return seconds, usage.ru_maxrss / 1024.0, output, usage.ru_utime + usage.ru_stime


def measure(film: Path, extra: list[str], fixed_sampling: bool) -> dict:
    with av.open(str(film)) as container:
        stream = container.streams.video[0]
        duration_s = float(stream.duration * stream.time_base)
    bitrate = film.stat().st_size * 8 / duration_s / 1e6
    work = Path(tempfile.mkdtemp(prefix="comfortkit-film-"))
    try:
        load_before = load_average()
        decode_only_s, _ = decode_seconds(film, to_rgb=False)
        decode_s, frames = decode_seconds(film, to_rgb=True)
        command = [
            sys.executable,
            "-m",
            "comfortkit",
            "analyze",
            str(film),
            "--cache-dir",
            str(work / "cache"),
            "-o",
            str(work / "out"),
            *extra,
        ]
        analyze_s, rss_mib, _, cpu_s = run_command(command)
        decode_after_s, _ = decode_seconds(film, to_rgb=True)
        decode_mean_s = (decode_s + decode_after_s) / 2
        rerun_s, _, _, rerun_cpu_s = run_command(command)
        summary = json.loads((work / "out" / "summary.json").read_text())
        report_files = len(list((work / "out" / "report").glob("*.png")))
        sheets = len(list((work / "out" / "report").glob("shot_*.png")))
        no_sheets_s, _, _, _ = run_command([*command, "--sheets", "none"])  # removes the sheets: counted before
        report_s = report_seconds(film, work / "cache", work / "report_alone")
        fixed_s, fixed_summary = None, None
        if fixed_sampling:
            fixed = [*command[:5], "--cache-dir", str(work / "cache_fixed"), "-o", str(work / "fixed"), *extra]
            fixed_s, _, _, _ = run_command([*fixed, "--sampling", "fixed"])
            fixed_summary = json.loads((work / "fixed" / "summary.json").read_text())
        with open(work / "out" / "frames.csv", newline="") as f:
            rows = list(csv.DictReader(f))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    verdicts = [s["verdict"] for s in summary["shots"]]
    shot_change_pct = (
        max(
            abs(a[column] - b[column])
            for a, b in zip(summary["shots"], fixed_summary["shots"], strict=True)
            for column in ("disp_p1_pct", "disp_p99_pct")
        )
        if fixed_summary
        else None
    )
    return {
        "film": film.name,
        "frames": frames,
        "duration_s": round(frames / FPS, 1),
        "bitrate_mbps": round(bitrate, 2),
        "shots": len(verdicts),
        "flagged_shots": sum(v != "ok" for v in verdicts),
        "report_pngs": report_files,
        "shot_sheets": sheets,
        "decode_only_s": round(decode_only_s, 2),
        "decode_rgb_s": round(decode_mean_s, 2),
        "decode_rgb_before_after_s": [round(decode_s, 2), round(decode_after_s, 2)],
        "analyze_s": round(analyze_s, 2),
        "analyze_cpu_pct": round(100 * cpu_s / analyze_s),
        "rerun_cpu_pct": round(100 * rerun_cpu_s / rerun_s),
        "decode_pass_cpu_pct": round(100 * (cpu_s - rerun_cpu_s) / (analyze_s - rerun_s)),
        "analyze_fixed_sampling_s": None if fixed_s is None else round(fixed_s, 2),
        "held_frames": sum(r["measured_frame"] != r["frame"] for r in rows),
        "analysed_frames": len(rows),
        "max_shot_p1_p99_change_vs_fixed_pct": None if shot_change_pct is None else round(shot_change_pct, 4),
        "verdicts_as_fixed": None
        if fixed_summary is None
        else verdicts == [s["verdict"] for s in fixed_summary["shots"]],
        "rerun_s": round(rerun_s, 2),
        "rerun_no_sheets_s": round(no_sheets_s, 2),
        "sheet_s": round((rerun_s - no_sheets_s) / sheets, 3) if sheets else None,
        "report_s": round(report_s, 2),
        "report_share": round(report_s / analyze_s, 3),
        "decode_only_realtime_factor": round(frames / FPS / decode_only_s, 2),
        "analyze_over_decode_rgb": round(analyze_s / decode_mean_s, 2),
        "realtime_factor": round(frames / FPS / analyze_s, 2),
        "peak_rss_mib": round(rss_mib, 1),
        "load_before": load_before,
        "load_after": load_average(),
    }


def accuracy_by_width(widths: list[int], out: Path) -> None:
    """Median |p1|/|p99| error (%W) per shot and over all frames on the ground-truth clip, per matching width."""
    import numpy as np

    sys.path.insert(0, str(HERE.parent / "tests"))
    from conftest import GROUND_TRUTH_SHOTS

    from comfortkit.analysis.run import analyze
    from comfortkit.analysis.settings import AnalysisSettings
    from comfortkit.groundtruth.synth import generate_clip

    work = Path(tempfile.mkdtemp(prefix="comfortkit-width-"))
    lines = [
        "# Matching width vs accuracy (benchmarks/film_speed.py --widths)",
        "",
        "Ground-truth clip of tests/test_analyze_accuracy.py (tsukuba, venus drifting, teddy; "
        "960x540 half-SBS, 8 analysed "
        f"frames/s). Median |measured - true| in %W. Load average before: {load_average()}.",
        "",
        "| width px | p1 all | p1 per shot | p99 all | p99 per shot | cuts | analyse s |",
        "|---|---|---|---|---|---|---|",
    ]
    try:
        clip = generate_clip(work / "truth.mp4", GROUND_TRUTH_SHOTS, eye_width_px=960, eye_height_px=540)
        for width in widths:
            start = time.perf_counter()
            result = analyze(
                clip.path,
                AnalysisSettings(analysis_fps=8.0, matching_width_px=width, cache_root=work / f"cache{width}"),
            )
            seconds = time.perf_counter() - start
            cells = []
            for column in ("disp_p1_pct", "disp_p99_pct"):
                truth = {t.frame: getattr(t, column) for t in clip.truth}
                error = np.abs(getattr(result.frames, column) - np.array([truth[int(f)] for f in result.frames.frame]))
                shots = result.frames.shot
                cells += [
                    f"{np.median(error):.3f}",
                    " / ".join(f"{np.median(error[shots == s]):.3f}" for s in sorted(set(shots))),
                ]
            cuts = "exact" if [s.start_frame for s in result.shots[1:]] == clip.cut_frames else "differ"
            lines.append(f"| {width} | {' | '.join(cells)} | {cuts} | {seconds:.1f} |")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    lines += ["", f"Load average after: {load_average()}.", ""]
    out.mkdir(parents=True, exist_ok=True)
    (out / "matching_width.md").write_text("\n".join(lines))
    print("\n".join(lines))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a 10x repeat (90 s, 40 shots) instead of 50x")
    parser.add_argument("--sheets", default=None, help="pass --sheets to comfort analyze (default: its default)")
    parser.add_argument("--widths", help="comma-separated matching widths: measure their accuracy instead")
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args()
    if args.widths:
        accuracy_by_width([int(w) for w in args.widths.split(",")], args.out)
        return
    extra = ["--sheets", args.sheets] if args.sheets else []
    rows, growth = [], {}
    for kind in GRAIN_SIGMA:
        short = repeated(segment(kind), 4)
        long = repeated(segment(kind), 10 if args.quick else 50)
        a, b = measure(short, extra, fixed_sampling=True), measure(long, extra, fixed_sampling=False)
        rows += [{"kind": kind, **a}, {"kind": kind, **b}]
        shots = max(1, b["shots"] - a["shots"])
        growth[kind] = {
            "report_ms_per_shot": round(1000 * (b["rerun_s"] - a["rerun_s"]) / shots, 1),
            "report_ms_per_shot_without_sheets": round(
                1000 * (b["rerun_no_sheets_s"] - a["rerun_no_sheets_s"]) / shots, 1
            ),
            "rss_long_over_short": round(b["peak_rss_mib"] / a["peak_rss_mib"], 3),
            "report_share_long": round((b["rerun_s"] - b["rerun_no_sheets_s"]) / b["analyze_s"], 3),
        }
    numbers = {
        "date": date.today().isoformat(),
        "rows": rows,
        "growth": growth,
        "sheets": args.sheets or "default",
        "machine": (
            f"{platform.machine()}, {os.cpu_count()} cores, "
            f"{platform.python_implementation()} {platform.python_version()}, no GPU"
        ),
    }
    name = "film_speed.quick" if args.quick else "film_speed"
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"{name}.json").write_text(json.dumps(numbers, indent=2) + "\n")
    lines = [
        "# Film speed (benchmarks/film_speed.py)",
        "",
        f"{numbers['date']}. Whole `comfort analyze FILM` (subprocess: start-up, analysis, every report file; default "
        f"settings{', --sheets ' + args.sheets if args.sheets else ''}) against PyAV decoding the same file to RGB, "
        "same run. 1920x1080 half-SBS H.264, 24 fps, four 2.25 s shots repeated: a clean film (no grain) and a grainy "
        f"one (fresh grain every frame, costly to decode). Machine: {numbers['machine']}; shared with other jobs: load "
        f"average (1/5/15 min) before and after each film is listed. Command: `python benchmarks/film_speed.py"
        f"{' --quick' if args.quick else ''}`.",
        "",
        "| film | frames | shots (flagged) | Mbit/s | decode only s (real time) | "
        "decode to RGB s: mean (before, after) | analyze s | "
        "analyze / decode to RGB | real time | CPU (of 200 %): whole, decode pass, start-up + report | "
        "rerun (full cache) s | rerun, --sheets none s | "
        "s per shot sheet | report alone s (of analyze) | peak RSS MiB | --sampling fixed s (/ decode to RGB) | "
        "held / due frames | "
        "max shot p1/p99 change vs fixed %W (verdicts same) | load before → after |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        fixed = (
            f"{r['analyze_fixed_sampling_s']} ({r['analyze_fixed_sampling_s'] / r['decode_rgb_s']:.2f})"
            if r["analyze_fixed_sampling_s"] is not None
            else "—"
        )
        change = (
            f"{r['max_shot_p1_p99_change_vs_fixed_pct']} ({'yes' if r['verdicts_as_fixed'] else 'NO'})"
            if r["verdicts_as_fixed"] is not None
            else "—"
        )
        lines.append(
            f"| {r['kind']}: {r['film']} | {r['frames']} ({r['duration_s']} s) | {r['shots']} ({r['flagged_shots']}) | "
            f"{r['bitrate_mbps']} | {r['decode_only_s']} ({r['decode_only_realtime_factor']}x) | "
            f"{r['decode_rgb_s']} ({', '.join(map(str, r['decode_rgb_before_after_s']))}) | "
            f"{r['analyze_s']} | **{r['analyze_over_decode_rgb']}** | "
            f"**{r['realtime_factor']}x** | {r['analyze_cpu_pct']} %, {r['decode_pass_cpu_pct']} %, "
            f"{r['rerun_cpu_pct']} % | {r['rerun_s']} | {r['rerun_no_sheets_s']} | "
            f"{r['sheet_s']} | {r['report_s']} ({100 * r['report_share']:.1f} %) | {r['peak_rss_mib']} | {fixed} | "
            f"{r['held_frames']} / {r['analysed_frames']} | "
            f"{change} | {r['load_before']} → {r['load_after']} |"
        )
    lines.append("")
    for kind, g in growth.items():
        lines.append(
            f"- {kind}: report growth **{g['report_ms_per_shot']} ms per shot** (rerun with a full cache, long minus "
            f"short, per extra shot), without the shot sheets **{g['report_ms_per_shot_without_sheets']} ms**; the "
            f"shot sheets are **{100 * g['report_share_long']:.0f} %** of the long film's command; peak RSS long / "
            f"short **{g['rss_long_over_short']}** (target <= 1.10)"
        )
    lines += [
        "- targets: analyze / decode to RGB <= 1.6 (clean) and <= 1.25 (grainy); shot sheets <= 40 ms each; the report "
        "alone <= 10 % of the clean long film's command",
        "",
    ]
    (args.out / f"{name}.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
