"""Analysis speed vs decode-only, and QC on vs off, on a 1080p half-SBS clip, measured in one run.

    python benchmarks/analyze_speed.py [--seconds 60] [--out benchmarks/results] [--qc-only]

The clip is rendered from the shipped Middlebury pairs and scikit-image's motorcycle (four
shots) with fresh film grain on every frame, 1920x1080 half-SBS H.264, and kept in
benchmarks/.clips for reruns (rendering it takes a few minutes, once). Timed, on the same file:
  decode-only: PyAV decode of every frame (threaded, as the pipeline decodes), no conversion;
  decode+RGB:  the same plus conversion of every frame to RGB;
  analyze:     `comfortkit.analysis.run.analyze` at default settings (QC on) with an empty cache;
  report:      writing the CSV/JSON/PNG report.
  QC on / off: `analyze` with the between-the-eyes QC (the default) and without (`--no-qc`),
               alternately, QC_RUNS times each (off, on, off, on, ...; fresh caches), the fastest kept;
               wall and process CPU seconds (the CPU ratio is the steadier one on a shared machine).
  QC measures: each per-frame QC measure alone on the first analysed frames' matching views
               (process CPU ms, median), and the eye signals per decoded frame.
Targets: analyze / decode-only <= 2.0 and analyze >= 4x real time at 24 fps (issue 2); QC on /
off <= 1.25 (issue 10). Writes analyze_speed.{json,md} (not with --qc-only) and
analyze_speed_qc.{json,md}. About 2 minutes on an idle 2-core machine once the clip exists (--qc-only: 1.5).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

import av
import numpy as np
from measuring import decode_seconds, load_average

from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings, analysed_frame, create_matcher, search_range_pct
from comfortkit.comfort.budget import budget_limits
from comfortkit.disparity import SearchRange
from comfortkit.groundtruth.synth import ShotSpec, generate_clip
from comfortkit.io.open import open_stereo
from comfortkit.io.pairs import motorcycle
from comfortkit.io.video import DecodeLog
from comfortkit.qc import colour, eye_order, frame, geometry, motion
from comfortkit.report.plots import write_plots
from comfortkit.report.tables import write_summary, write_tables

HERE = Path(__file__).resolve().parent
MEASURED_FRAMES = 30
"""Analysed frames on which each QC measure is timed alone."""
QC_RUNS = 3
"""Runs of `analyze` with QC on and with QC off, alternating."""


def make_clip(seconds: float) -> Path:
    path = HERE / ".clips" / f"bench_hsbs_1080p_{seconds:g}s.mp4"
    if path.exists():
        return path
    frames = int(round(seconds * 24 / 4))
    shots = [
        ShotSpec("teddy", frames, 45.0),
        ShotSpec("motorcycle", frames, 20.0),
        ShotSpec("venus", frames, 60.0),
        ShotSpec("tsukuba", frames, 40.0),
    ]
    generate_clip(
        path,
        shots,
        eye_width_px=1920,
        eye_height_px=1080,
        layout="hsbs",
        crf=17,
        grain_sigma=3.0,
        pairs={"motorcycle": motorcycle()},
    )
    return path


def timed_analyze(clip: Path, cache: Path, qc: bool):
    """(wall s, process CPU s, result) of one analysis with an empty cache."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = analyze(clip, AnalysisSettings(cache_root=cache, qc=qc))
    return time.perf_counter() - wall, time.process_time() - cpu, result


def qc_on_off(clip: Path, cache: Path) -> dict:
    """The fastest of QC_RUNS alternating runs each, QC off then on (so neither always runs first)."""
    runs: dict[bool, list[tuple[float, float]]] = {False: [], True: []}
    for n, qc in enumerate((False, True) * QC_RUNS):
        wall, cpu, _ = timed_analyze(clip, cache / f"run{n}", qc)
        runs[qc].append((wall, cpu))
    best = {qc: (min(w for w, _ in r), min(c for _, c in r)) for qc, r in runs.items()}
    return {
        "no_qc_wall_s": [round(w, 2) for w, _ in runs[False]],
        "no_qc_cpu_s": [round(c, 2) for _, c in runs[False]],
        "qc_wall_s": [round(w, 2) for w, _ in runs[True]],
        "qc_cpu_s": [round(c, 2) for _, c in runs[True]],
        "qc_over_no_qc_wall": round(best[True][0] / best[False][0], 3),
        "qc_over_no_qc_cpu": round(best[True][1] / best[False][1], 3),
    }


def qc_measures(clip: Path) -> dict:
    """Median process CPU ms of each QC measure alone per analysed frame, and of the eye signals per decoded frame."""
    settings = AnalysisSettings()
    source = open_stereo(clip)
    lo_pct, hi_pct = search_range_pct(budget_limits(settings.budget, settings.display), settings.display)
    width = settings.matching_width_px
    search = SearchRange(lo_pct * width / 100.0, hi_pct * width / 100.0)
    matcher = create_matcher(settings)
    signals = motion.EyeSignals(source.eye_width_px, source.eye_height_px)
    times: dict[str, list[float]] = {
        "matcher": [],
        "geometry": [],
        "colour": [],
        "eye_order": [],
        "frame_qc": [],
        "eye_signals": [],
    }

    def clocked(name, function, *args):
        start = time.process_time()
        value = function(*args)
        times[name].append(1000.0 * (time.process_time() - start))
        return value

    measured = 0
    for decoded in source.frames(DecodeLog()):
        clocked("eye_signals", lambda d=decoded: signals.feed(d.index, *motion.eye_lumas(source, d)))
        if not analysed_frame(decoded.index, source.info.fps, settings.analysis_fps):
            continue
        left, right = source.views_rgb(decoded, width)
        disparity = clocked("matcher", matcher.match, left, right, search)
        clocked("geometry", geometry.measure_geometry, left, right, source.eye_height_px)
        clocked("colour", colour.measure_colour, *frame.colour_views(left, right, disparity))
        clocked("eye_order", eye_order.order_votes, left, disparity)
        clocked("frame_qc", frame.frame_qc, decoded.index, left, right, disparity, source.eye_height_px)
        measured += 1
        if measured >= MEASURED_FRAMES:
            break
    per_frame = {f"{name}_ms": round(float(np.median(values)), 2) for name, values in times.items()}
    return {"measured_frames": measured, **per_frame}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--out", type=Path, default=HERE / "results")
    parser.add_argument("--qc-only", action="store_true", help="only QC on vs off and the QC measures")
    args = parser.parse_args()
    clip = make_clip(args.seconds)
    load_before = load_average()
    with av.open(str(clip)) as container:
        stream = container.streams.video[0]
        bitrate_mbps = clip.stat().st_size * 8 / float(stream.duration * stream.time_base) / 1e6
        width, height = stream.codec_context.width, stream.codec_context.height
    machine = (
        f"{platform.machine()}, {os.cpu_count()} cores, "
        f"{platform.python_implementation()} {platform.python_version()}, no GPU"
    )
    settings = AnalysisSettings()
    cache = Path(tempfile.mkdtemp(prefix="comfortkit-bench-cache-"))
    out = Path(tempfile.mkdtemp(prefix="comfortkit-bench-out-"))
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        if not args.qc_only:
            decode_s, frames = decode_seconds(clip, to_rgb=False)
            decode_rgb_s, _ = decode_seconds(clip, to_rgb=True)
            analyze_s, _, result = timed_analyze(clip, cache / "analyze", qc=True)
            start = time.perf_counter()
            write_tables(result, out)
            write_plots(result, out / "report")
            write_summary(result, out)
            report_s = time.perf_counter() - start
            write_analyze_speed(
                args.out,
                clip,
                width,
                height,
                frames,
                bitrate_mbps,
                settings,
                result,
                machine,
                {
                    "decode_only_s": decode_s,
                    "decode_rgb_s": decode_rgb_s,
                    "analyze_s": analyze_s,
                    "report_s": report_s,
                },
            )
        on_off = qc_on_off(clip, cache)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        shutil.rmtree(out, ignore_errors=True)
    measures = qc_measures(clip)
    numbers = {
        "clip": clip.name,
        "frame_width_px": width,
        "frame_height_px": height,
        "bitrate_mbps": round(bitrate_mbps, 2),
        "matcher": settings.matcher,
        "analysis_fps": settings.analysis_fps,
        "matching_width_px": settings.matching_width_px,
        **on_off,
        **measures,
        "load_average_1_5_15": f"{load_before}/{load_average()}",
        "machine": machine,
    }
    (args.out / "analyze_speed_qc.json").write_text(json.dumps(numbers, indent=2) + "\n")
    lines = [
        "# Analysis speed with QC on vs off (benchmarks/analyze_speed.py, issue 10)",
        "",
        f"Clip: {clip.name}, {width}x{height} half-SBS H.264, {numbers['bitrate_mbps']} Mbit/s with film grain. "
        f"Settings: defaults (matcher {settings.matcher}, {settings.analysis_fps:g} analysed frames/s, matching "
        f"width {settings.matching_width_px} px), empty cache. Machine: {machine}; load average (1/5/15 min) "
        f"before / after: {numbers['load_average_1_5_15']}.",
        "",
        "| analyze | wall s, each run | process CPU s, each run |",
        "|---|---|---|",
        f"| --no-qc | {', '.join(map(str, on_off['no_qc_wall_s']))} | {', '.join(map(str, on_off['no_qc_cpu_s']))} |",
        f"| QC on (default) | {', '.join(map(str, on_off['qc_wall_s']))} | {', '.join(map(str, on_off['qc_cpu_s']))} |",
        "",
        f"- QC on / QC off (fastest run of each): wall **{on_off['qc_over_no_qc_wall']}**, "
        f"CPU **{on_off['qc_over_no_qc_cpu']}** (target <= 1.25)",
        "",
        f"Each measure alone, median process CPU ms on the first {measures['measured_frames']} analysed frames "
        f"(matching views {settings.matching_width_px} px wide); the eye signals per decoded frame:",
        "",
        "| matcher | geometry | colour, focus | eye order | frame_qc (all three) | eye signals / decoded frame |",
        "|---|---|---|---|---|---|",
        f"| {measures['matcher_ms']} | {measures['geometry_ms']} | {measures['colour_ms']} | "
        f"{measures['eye_order_ms']} | {measures['frame_qc_ms']} | {measures['eye_signals_ms']} |",
        "",
    ]
    (args.out / "analyze_speed_qc.md").write_text("\n".join(lines))
    print("\n".join(lines))


def write_analyze_speed(folder, clip, width, height, frames, bitrate_mbps, settings, result, machine, seconds) -> None:
    """analyze_speed.{json,md}: decode-only, decode+RGB, analyze and report against the targets of issue 2."""
    decode_s, decode_rgb_s, analyze_s = seconds["decode_only_s"], seconds["decode_rgb_s"], seconds["analyze_s"]
    duration_s = frames / 24.0
    numbers = {
        "clip": clip.name,
        "frame_width_px": width,
        "frame_height_px": height,
        "frames": frames,
        "duration_s": duration_s,
        "bitrate_mbps": round(bitrate_mbps, 2),
        "matcher": settings.matcher,
        "analysis_fps": settings.analysis_fps,
        "matching_width_px": settings.matching_width_px,
        "analysed_frames": len(result.frames),
        "held_frames": int(result.frames.held().sum()),
        "shots_found": len(result.shots),
        **{name: round(value, 2) for name, value in seconds.items()},
        "analyze_over_decode_only": round(analyze_s / decode_s, 2),
        "analyze_over_decode_rgb": round(analyze_s / decode_rgb_s, 2),
        "realtime_factor": round(duration_s / analyze_s, 2),
        "decode_fps": round(frames / decode_s, 1),
        "analyze_fps": round(frames / analyze_s, 1),
        "load_average_1_5_15": load_average(),
        "machine": machine,
    }
    (folder / "analyze_speed.json").write_text(json.dumps(numbers, indent=2) + "\n")
    lines = [
        "# Analysis speed (benchmarks/analyze_speed.py)",
        "",
        f"Clip: {clip.name}, {width}x{height} half-SBS H.264, {frames} frames ({duration_s:.1f} s at 24 fps), "
        f"{numbers['bitrate_mbps']} Mbit/s with film grain; {numbers['shots_found']} shots found (4 rendered).",
        f"Settings: defaults (matcher {settings.matcher}, {settings.analysis_fps:g} analysed frames/s, matching width "
        f"{settings.matching_width_px} px; {numbers['analysed_frames']} frames due, "
        f"{numbers['held_frames']} of them held by adaptive sampling). Machine: {machine}.",
        "",
        "| step | seconds | frames/s |",
        "|---|---|---|",
        f"| decode only | {decode_s:.2f} | {frames / decode_s:.0f} |",
        f"| decode + RGB conversion | {decode_rgb_s:.2f} | {frames / decode_rgb_s:.0f} |",
        f"| analyze (default settings, QC on, empty cache) | {analyze_s:.2f} | {frames / analyze_s:.0f} |",
        f"| report (CSV, JSON, PNG) | {seconds['report_s']:.2f} | |",
        "",
        f"- analyze / decode-only: **{numbers['analyze_over_decode_only']}** (target <= 2.0)",
        f"- analyze / decode+RGB: {numbers['analyze_over_decode_rgb']}",
        f"- real-time factor: **{numbers['realtime_factor']}x** (target >= 4x at 24 fps)",
        f"- load average (1/5/15 min) after: {numbers['load_average_1_5_15']}",
        "- QC on vs off: analyze_speed_qc.md",
        "",
    ]
    (folder / "analyze_speed.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
