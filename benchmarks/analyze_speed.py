"""Analysis speed vs decode-only on a >= 30 s 1080p half-SBS clip, measured in one run.

    python benchmarks/analyze_speed.py [--seconds 32] [--out benchmarks/results]

The clip is rendered from the shipped Middlebury pairs and scikit-image's motorcycle (four
8 s shots) with fresh film grain on every frame, 1920x1080 half-SBS H.264, and kept in
benchmarks/.clips for reruns. Timed, on the same file, in this order:
  decode-only: PyAV decode of every frame (threaded, as the pipeline decodes), no conversion;
  decode+RGB:  the same plus conversion of every frame to RGB;
  analyze:     `comfortkit.pipeline.analyze` at default settings (QC on) with an empty cache;
  analyze --no-qc: the same without the between-the-eyes QC (issue 10: QC adds <= 25 %);
  report:      writing the CSV/JSON/PNG report.
Targets (issue 2): analyze / decode-only <= 2.0, and analyze >= 4x real time at 24 fps.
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

from comfortkit.io.pairs import motorcycle
from comfortkit.pipeline import AnalysisSettings, analyze
from comfortkit.report.plots import write_plots
from comfortkit.report.tables import write_summary, write_tables
from comfortkit.synth import ShotSpec, generate_clip

HERE = Path(__file__).resolve().parent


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


def decode_only(path: Path, to_rgb: bool) -> tuple[float, int]:
    start = time.perf_counter()
    count = 0
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        stream.thread_type = "AUTO"
        for frame in container.decode(stream):
            if to_rgb:
                frame.to_ndarray(format="rgb24")
            count += 1
    return time.perf_counter() - start, count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=32.0)
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args()
    clip = make_clip(args.seconds)
    load_before = " ".join(open("/proc/loadavg").read().split()[:3])
    with av.open(str(clip)) as container:
        stream = container.streams.video[0]
        bitrate_mbps = clip.stat().st_size * 8 / float(stream.duration * stream.time_base) / 1e6
        width, height = stream.codec_context.width, stream.codec_context.height
    decode_s, frames = decode_only(clip, to_rgb=False)
    decode_rgb_s, _ = decode_only(clip, to_rgb=True)
    cache = Path(tempfile.mkdtemp(prefix="comfortkit-bench-cache-"))
    out = Path(tempfile.mkdtemp(prefix="comfortkit-bench-out-"))
    try:
        settings = AnalysisSettings(cache_root=cache)
        start = time.perf_counter()
        result = analyze(clip, settings)
        analyze_s = time.perf_counter() - start
        start = time.perf_counter()
        write_tables(result, out)
        write_plots(result, out / "report")
        write_summary(result, out)
        report_s = time.perf_counter() - start
        start = time.perf_counter()
        analyze(clip, AnalysisSettings(cache_root=cache / "no-qc", qc=False))
        no_qc_s = time.perf_counter() - start
    finally:
        shutil.rmtree(cache, ignore_errors=True)
        shutil.rmtree(out, ignore_errors=True)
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
        "shots_found": len(result.shots),
        "decode_only_s": round(decode_s, 2),
        "decode_rgb_s": round(decode_rgb_s, 2),
        "analyze_s": round(analyze_s, 2),
        "report_s": round(report_s, 2),
        "analyze_no_qc_s": round(no_qc_s, 2),
        "qc_over_no_qc": round(analyze_s / no_qc_s, 3),
        "load_average_1_5_15": load_before + "/" + " ".join(open("/proc/loadavg").read().split()[:3]),
        "analyze_over_decode_only": round(analyze_s / decode_s, 2),
        "analyze_over_decode_rgb": round(analyze_s / decode_rgb_s, 2),
        "realtime_factor": round(duration_s / analyze_s, 2),
        "decode_fps": round(frames / decode_s, 1),
        "analyze_fps": round(frames / analyze_s, 1),
        "machine": (
            f"{platform.machine()}, {os.cpu_count()} cores, "
            f"{platform.python_implementation()} {platform.python_version()}, no GPU"
        ),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "analyze_speed.json").write_text(json.dumps(numbers, indent=2) + "\n")
    lines = [
        "# Analysis speed (benchmarks/analyze_speed.py)",
        "",
        f"Clip: {numbers['clip']}, {width}x{height} half-SBS H.264, {frames} frames ({duration_s:.1f} s at 24 fps), "
        f"{numbers['bitrate_mbps']} Mbit/s with film grain; {numbers['shots_found']} shots found (4 rendered).",
        f"Settings: defaults (matcher {settings.matcher}, {settings.analysis_fps:g} analysed frames/s, matching width "
        f"{settings.matching_width_px} px; {numbers['analysed_frames']} frames matched). "
        f"Machine: {numbers['machine']}.",
        "",
        "| step | seconds | frames/s |",
        "|---|---|---|",
        f"| decode only | {decode_s:.2f} | {frames / decode_s:.0f} |",
        f"| decode + RGB conversion | {decode_rgb_s:.2f} | {frames / decode_rgb_s:.0f} |",
        f"| analyze (default settings, empty cache) | {analyze_s:.2f} | {frames / analyze_s:.0f} |",
        f"| analyze --no-qc (same, QC off) | {no_qc_s:.2f} | {frames / no_qc_s:.0f} |",
        f"| report (CSV, JSON, PNG) | {report_s:.2f} | |",
        "",
        f"- QC on / QC off: **{numbers['qc_over_no_qc']}** (target <= 1.25)",
        f"- load average (1/5/15 min) before / after: {numbers['load_average_1_5_15']}",
        f"- analyze / decode-only: **{numbers['analyze_over_decode_only']}** (target <= 2.0)",
        f"- analyze / decode+RGB: {numbers['analyze_over_decode_rgb']}",
        f"- real-time factor: **{numbers['realtime_factor']}x** (target >= 4x at 24 fps)",
        "",
    ]
    (args.out / "analyze_speed.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
