"""Re-render speed: HIT re-render vs encode-only, and anaglyph conversion vs FFmpeg's stereo3d, on one clip.

Usage: python benchmarks/render_speed.py [VIDEO] [--out benchmarks/results/render_speed.md]
Default clip: ../shared/data/video/gvr_congo_TB360.mp4 (real top-bottom stereo, 1920x1080, 300 frames).

Targets (issue 3): re-render throughput >= 70 % of encode-only with the same codec settings in
the same run; anaglyph conversion time <= 1.5x FFmpeg's ``stereo3d`` on the same clip. FFmpeg
is the imageio-ffmpeg binary (a dev dependency).
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import av
import cv2
import numpy as np

from comfortkit.io.video import DecodeLog, open_stereo
from comfortkit.io.writer import EncodeSettings
from comfortkit.render.anaglyph import FFMPEG_NAMES, anaglyph
from comfortkit.render.rerender import FramePlan, rerender, stored_views

DEFAULT_CLIP = Path(__file__).resolve().parents[2] / "shared" / "data" / "video" / "gvr_congo_TB360.mp4"
FFMPEG_INPUT_FORMATS = {"sbs": "sbsl", "hsbs": "sbs2l", "tab": "abl", "htab": "ab2l"}


REPEATS = 3
"""Every timing is the best of this many runs, the variants interleaved, so a busy machine hurts all alike."""


def timed(run) -> float:
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def best_times(runs: dict) -> dict:
    """The best of REPEATS interleaved runs of every variant."""
    times = {name: [] for name in runs}
    for _ in range(REPEATS):
        for name, run in runs.items():
            times[name].append(timed(run))
    return {name: min(values) for name, values in times.items()}


def trimmed(clip: Path, frames: int, target: Path) -> Path:
    """The first ``frames`` video frames of ``clip`` (packets copied, from the first keyframe), audio left out."""
    with av.open(str(clip)) as source, av.open(str(target), "w") as out:
        stream = out.add_stream_from_template(source.streams.video[0])
        for count, packet in enumerate(p for p in source.demux(source.streams.video[0]) if p.dts is not None):
            if count >= frames:
                break
            packet.stream = stream
            out.mux(packet)
    return target


def ffmpeg_run(ffmpeg: str, clip: Path, video_filter: str):
    return lambda: subprocess.run([ffmpeg, "-v", "error", "-i", str(clip), "-an", "-vf", video_filter, "-f", "null", "-"], check=True)


def our_anaglyph(source, method: str, convert: list[float]):
    """Decode to RGB and convert every frame: the same stored per-eye views FFmpeg's filter sees.

    Appends each run's conversion-only time to ``convert``.
    """
    def run():
        spent = 0.0
        for decoded in source.frames(DecodeLog()):
            left, right = stored_views(source, decoded)
            start = time.perf_counter()
            anaglyph(left, right, method)
            spent += time.perf_counter() - start
        convert.append(spent)
    return run


def rerender_rows(source, count: int, encode: EncodeSettings, folder: Path) -> tuple[list[str], list[float]]:
    """Table rows and the throughput ratios (constant shift: packed; packed + anaglyph) for one encoder setting.

    Two plans: a constant sub-pixel shift (what the L1 trajectory gives a steady shot: piecewise
    constant) and a continuous drift over ±1.5 %W (the speed limit at work: every frame moves,
    which also makes the encoder's job harder).
    """
    frames = count + 16
    constant = FramePlan(np.full(frames, 0.8 * source.eye_width_px / 100.0 + 0.37), *np.zeros((3, frames)))
    drift = FramePlan(np.linspace(-1.5, 1.5, frames) * source.eye_width_px / 100.0 + 0.37, *np.zeros((3, frames)))
    still = FramePlan.unshifted(frames)
    slope = f"{np.diff(drift.shift_px)[0]:.2f} px/frame"
    layout = source.layout
    packed = lambda plan: lambda: rerender(source, plan, folder / "p.mp4", layout, None, "dubois", encode)  # noqa: E731
    both = lambda plan: lambda: rerender(source, plan, folder / "b.mp4", layout, folder / "b.ana.mp4", "dubois", encode)  # noqa: E731
    best = best_times({
        "encode-only, packed output (Δ = 0)": packed(still),
        "re-render, constant sub-pixel Δ, packed output": packed(constant),
        f"re-render, Δ drifting {slope}, packed output": packed(drift),
        "encode-only, packed + anaglyph outputs (Δ = 0)": both(still),
        "re-render, constant sub-pixel Δ, packed + anaglyph": both(constant),
        f"re-render, Δ drifting {slope}, packed + anaglyph": both(drift),
    })
    times = list(best.values())
    rows = [f"| {encode.preset} | {name} | {t:.2f} | {count / t:.1f} | {100 * times[3 * (i // 3)] / t:.0f} % |"
            for i, (name, t) in enumerate(best.items())]
    return rows, [times[0] / times[1], times[3] / times[4], times[0] / times[2], times[3] / times[5]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("video", nargs="?", type=Path, default=DEFAULT_CLIP)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "render_speed.md")
    parser.add_argument("--presets", default="veryfast,medium", help="x264 presets to compare at (medium: the recipes' default).")
    parser.add_argument("--crf", type=int, default=18)
    parser.add_argument("--frames", type=int, default=90, help="Frames of the clip to use.")
    args = parser.parse_args()
    import imageio_ffmpeg

    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    original = open_stereo(args.video)
    folder = Path(tempfile.mkdtemp(prefix="render_speed."))
    clip = trimmed(args.video, args.frames, folder / "clip.mp4")
    source = open_stereo(clip, layout=original.layout.name)
    count = min(args.frames, original.info.frame_count)
    fmt = FFMPEG_INPUT_FORMATS[source.layout.name]

    table, verdicts = [], []
    for preset in args.presets.split(","):
        rows, ratios = rerender_rows(source, count, EncodeSettings("libx264", args.crf, preset), folder)
        table += rows
        verdicts.append(f"{preset}, constant Δ: {'met' if ratios[0] >= 0.7 else 'NOT met'} ({100 * ratios[0]:.0f} %) packed, "
                        f"{'met' if ratios[1] >= 0.7 else 'NOT met'} ({100 * ratios[1]:.0f} %) packed + anaglyph; "
                        f"drifting Δ: {100 * ratios[2]:.0f} % / {100 * ratios[3]:.0f} %")
    convert: list[float] = []
    best = best_times({"ffmpeg_decode": ffmpeg_run(ffmpeg, clip, "format=rgb24"),
                       "ffmpeg_arcd": ffmpeg_run(ffmpeg, clip, f"stereo3d={fmt}:{FFMPEG_NAMES['dubois']}"),
                       "ours_total": our_anaglyph(source, "dubois", convert)})
    shutil.rmtree(folder)
    ffmpeg_arcd, ours_total, ours_convert = best["ffmpeg_arcd"], best["ours_total"], min(convert)
    ffmpeg_convert = max(ffmpeg_arcd - best["ffmpeg_decode"], 1e-9)

    load = os.getloadavg()
    lines = [
        "# Re-render speed",
        "",
        f"Clip: the first {count} frames of `{args.video.name}` ({original.info.description}), layout {source.layout.name} "
        f"(eye {source.eye_width_px}x{source.eye_height_px}). Encoder libx264 crf {args.crf}, yuv420p.",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPU cores, Python {sys.version.split()[0]}, "
        f"PyAV {av.__version__}, OpenCV {cv2.__version__}; load average at the end {load[0]:.1f} / {load[1]:.1f} "
        f"(other sessions share the cores: every time is the best of {REPEATS} interleaved runs, every ratio from the same run).",
        "Command: `python benchmarks/render_speed.py" + ("" if args.video == DEFAULT_CLIP else f" {args.video}") + "`",
        "",
        "## Re-render throughput vs encode-only (decode, pack, encode; same settings, same run)",
        "",
        "| preset | pass | time (s) | fps | throughput vs encode-only |",
        "|---|---|---|---|---|",
        *table,
        "",
        "Target ≥ 70 %: " + "; ".join(verdicts) + ".",
        "",
        f"## Anaglyph (Dubois red/cyan) vs FFmpeg `stereo3d={fmt}:arcd`, {count} frames",
        "",
        "| | ours (s) | FFmpeg (s) | ratio |",
        "|---|---|---|---|",
        f"| decode to RGB + convert, whole clip | {ours_total:.2f} | {ffmpeg_arcd:.2f} | {ours_total / ffmpeg_arcd:.2f}x |",
        f"| conversion alone (FFmpeg: with filter − `format=rgb24` only) | {ours_convert:.2f} | {ffmpeg_convert:.2f} | "
        f"{ours_convert / ffmpeg_convert:.1f}x |",
        f"| conversion per frame (ms) | {1000 * ours_convert / count:.1f} | {1000 * ffmpeg_convert / count:.1f} | |",
        "",
        f"Target ≤ 1.5x on the clip: {'met' if ours_total / ffmpeg_arcd <= 1.5 else 'NOT met'} "
        f"({ours_total / ffmpeg_arcd:.2f}x; FFmpeg's conversion is hand-written SIMD, ours is bit-exact with it, tests/test_anaglyph.py).",
        "",
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
