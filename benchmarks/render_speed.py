"""Re-render speed: HIT re-render vs encode-only, and anaglyph conversion vs FFmpeg's stereo3d, on one clip.

Usage: python benchmarks/render_speed.py [VIDEO] [--out benchmarks/results/render_speed.md]
Default clip: ../shared/data/video/gvr_congo_TB360.mp4 (real top-bottom stereo, 1920x1080, 300 frames).

Targets (issue 11): re-render throughput with a shift drifting every frame >= 90 % of encode-only
with the same codec settings in the same run; the bit-exact Dubois anaglyph <= 1.0x FFmpeg's
``stereo3d`` time on the same clip (decode to RGB + convert). FFmpeg is the imageio-ffmpeg binary
(a dev dependency). A third pass encodes the re-render's own frames, rendered beforehand: how much
of the gap is the encoder's work on moving pictures, how much is ours.
"""

from __future__ import annotations

import argparse
import contextlib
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

from comfortkit.io.open import open_stereo
from comfortkit.io.output_settings import EncodeSettings
from comfortkit.io.video import DecodeLog
from comfortkit.io.writer import video_writer
from comfortkit.render.anaglyph import anaglyph
from comfortkit.render.anaglyph_methods import METHODS
from comfortkit.render.hit import shift_views
from comfortkit.render.rerender import RENDER_AHEAD, FramePlan, rerender, wide_views
from comfortkit.runtime.threads import mapped_ahead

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
    return lambda: subprocess.run(
        [ffmpeg, "-v", "error", "-i", str(clip), "-an", "-vf", video_filter, "-f", "null", "-"], check=True
    )


def our_anaglyph(source, method: str, convert: list[float]):
    """Decode to RGB and convert every frame: the same stored per-eye views FFmpeg's filter sees, the RGB
    conversion and the anaglyph on the render thread while the main thread decodes, as in a re-render.

    Appends each run's conversion-only time to ``convert``.
    """

    def converted(decoded) -> float:
        left, right = source.stored_views(decoded)
        start = time.perf_counter()
        anaglyph(left, right, method)
        return time.perf_counter() - start

    def run():
        convert.append(sum(mapped_ahead(converted, source.frames(DecodeLog()), RENDER_AHEAD, "bench-anaglyph")))

    return run


def rendered_frames(source, plan: FramePlan, with_anaglyph: bool) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """Every (packed, anaglyph) frame a re-render with ``plan`` writes, in memory (the same calls as rerender)."""
    n, h = source.eye_width_px, source.eye_height_px
    eye_size = source.layout.stored_eye_size(*source.layout.frame_size(n, h))
    frames = []
    for decoded in source.frames(DecodeLog()):
        left, right = source.stored_views(decoded)
        settings = plan.frame_settings(decoded.index, n, h)
        packed = np.empty((eye_size[1] * source.layout.rows, eye_size[0] * source.layout.columns, 3), np.uint8)
        halves = source.layout.split(packed)
        shift_views(left, right, output_size=eye_size, out=halves, **settings)
        frames.append(
            (packed, anaglyph(*wide_views(left, right, halves, eye_size, settings)) if with_anaglyph else None)
        )
    return frames


def encode_rendered(source, frames, folder: Path, encode: EncodeSettings):
    """Decode the clip (to RGB, as a re-render does) and encode the frames rendered beforehand, the conversions
    overlapped with decoding and encoding as in a re-render."""

    def run():
        with contextlib.ExitStack() as stack:
            packed, wide = frames[0]
            writers = [
                stack.enter_context(
                    video_writer(folder / name, source.info.path, frame.shape[1], frame.shape[0], encode)
                )
                for name, frame in (("r.mp4", packed), ("r.ana.mp4", wide))
                if frame is not None
            ]

            def prepared(item):
                decoded, pictures = item
                source.stored_views(decoded)
                return [writer.prepare(picture, decoded.frame.pts) for writer, picture in zip(writers, pictures)]

            rendered = zip(source.frames(DecodeLog()), frames)
            for ready in mapped_ahead(prepared, rendered, RENDER_AHEAD, "bench-render"):
                for writer, frame in zip(writers, ready):
                    writer.encode(frame)

    return run


def rerender_rows(source, count: int, encode: EncodeSettings, folder: Path) -> tuple[list[str], dict]:
    """Table rows and the throughput ratios for one encoder setting.

    Two plans: a constant sub-pixel shift (what the L1 trajectory gives a steady shot: piecewise
    constant) and a continuous drift over ±1.5 %W (the speed limit at work: every frame moves,
    which also makes the encoder's job harder: the third pass encodes those very frames).
    """
    frames = count + 16
    constant = FramePlan(np.full(frames, 0.8 * source.eye_width_px / 100.0 + 0.37), *np.zeros((3, frames)))
    drift = FramePlan(np.linspace(-1.5, 1.5, frames) * source.eye_width_px / 100.0 + 0.37, *np.zeros((3, frames)))
    still = FramePlan.unshifted(frames)
    slope = f"{np.diff(drift.shift_px)[0]:.2f} px/frame"
    layout = source.layout
    packed = lambda plan: lambda: rerender(source, plan, folder / "p.mp4", layout, None, "dubois", encode)  # noqa: E731
    both = lambda plan: lambda: rerender(source, plan, folder / "b.mp4", layout, folder / "b.ana.mp4", "dubois", encode)  # noqa: E731
    passes = {}
    for outputs, run, with_anaglyph in (("packed output", packed, False), ("packed + anaglyph", both, True)):
        passes[f"encode-only, {outputs} (Δ = 0)"] = run(still)
        passes[f"re-render, constant sub-pixel Δ, {outputs}"] = run(constant)
        passes[f"re-render, Δ drifting {slope}, {outputs}"] = run(drift)
        passes[f"encode-only, the drifting re-render's frames (rendered beforehand), {outputs}"] = encode_rendered(
            source, rendered_frames(source, drift, with_anaglyph), folder, encode
        )
    best = best_times(passes)
    times = list(best.values())
    rows = [
        f"| {encode.preset} | {name} | {t:.2f} | {count / t:.1f} | {100 * times[4 * (i // 4)] / t:.0f} % |"
        for i, (name, t) in enumerate(best.items())
    ]
    ratios = {
        "constant": (times[0] / times[1], times[4] / times[5]),
        "drift": (times[0] / times[2], times[4] / times[6]),
        "drift_vs_same_frames": (times[3] / times[2], times[7] / times[6]),
    }
    return rows, ratios


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("video", nargs="?", type=Path, default=DEFAULT_CLIP)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "render_speed.md")
    parser.add_argument(
        "--presets", default="veryfast,medium", help="x264 presets to compare at (medium: the recipes' default)."
    )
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

    load_before = os.getloadavg()
    table, verdicts = [], []
    percent = lambda pair: " / ".join(f"{100 * r:.0f} %" for r in pair)  # noqa: E731
    for preset in args.presets.split(","):
        rows, ratios = rerender_rows(source, count, EncodeSettings("libx264", args.crf, preset), folder)
        table += rows
        verdicts.append(
            f"{preset}: drifting Δ {percent(ratios['drift'])} "
            f"({'met' if min(ratios['drift']) >= 0.9 else 'NOT met'}); constant Δ {percent(ratios['constant'])}; "
            f"drifting Δ vs encoding the same frames {percent(ratios['drift_vs_same_frames'])}"
        )
    convert: list[float] = []
    best = best_times(
        {
            "ffmpeg_decode": ffmpeg_run(ffmpeg, clip, "format=rgb24"),
            "ffmpeg_arcd": ffmpeg_run(ffmpeg, clip, f"stereo3d={fmt}:{METHODS['dubois'].ffmpeg_name}"),
            "ours_total": our_anaglyph(source, "dubois", convert),
        }
    )
    shutil.rmtree(folder)
    ffmpeg_arcd, ours_total, ours_convert = best["ffmpeg_arcd"], best["ours_total"], min(convert)
    ffmpeg_convert = max(ffmpeg_arcd - best["ffmpeg_decode"], 1e-9)

    load = os.getloadavg()
    lines = [
        "# Re-render speed",
        "",
        f"Clip: the first {count} frames of `{args.video.name}` ({original.info.description}), "
        f"layout {source.layout.name} "
        f"(eye {source.eye_width_px}x{source.eye_height_px}). Encoder libx264 crf {args.crf}, yuv420p.",
        f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPU cores, "
        f"Python {sys.version.split()[0]}, "
        f"PyAV {av.__version__}, OpenCV {cv2.__version__}; "
        f"load average (1 / 5 min) {load_before[0]:.1f} / {load_before[1]:.1f} "
        f"at the start, {load[0]:.1f} / {load[1]:.1f} at the end "
        f"(other sessions share the cores: every time is the best of {REPEATS} interleaved runs, "
        "every ratio from the same run).",
        "Command: `python benchmarks/render_speed.py" + ("" if args.video == DEFAULT_CLIP else f" {args.video}") + "`",
        "",
        "## Re-render throughput vs encode-only (decode, pack, encode; same settings, same run)",
        "",
        "| preset | pass | time (s) | fps | throughput vs encode-only |",
        "|---|---|---|---|---|",
        *table,
        "",
        "Throughput vs encode-only (packed / packed + anaglyph), target ≥ 90 % with Δ drifting: "
        + "; ".join(verdicts)
        + ".",
        "",
        f"## Anaglyph (Dubois red/cyan) vs FFmpeg `stereo3d={fmt}:arcd`, {count} frames",
        "",
        "| | ours (s) | FFmpeg (s) | ratio |",
        "|---|---|---|---|",
        f"| decode to RGB + convert, whole clip | {ours_total:.2f} | {ffmpeg_arcd:.2f} | "
        f"{ours_total / ffmpeg_arcd:.2f}x |",
        f"| conversion alone (FFmpeg: with filter − `format=rgb24` only) | {ours_convert:.2f} | {ffmpeg_convert:.2f} | "
        f"{ours_convert / ffmpeg_convert:.1f}x |",
        f"| conversion per frame (ms) | {1000 * ours_convert / count:.1f} | {1000 * ffmpeg_convert / count:.1f} | |",
        "",
        f"Target ≤ 1.0x on the clip: {'met' if ours_total / ffmpeg_arcd <= 1.0 else 'NOT met'} "
        f"({ours_total / ffmpeg_arcd:.2f}x; ours is bit-exact with FFmpeg's, tests/test_anaglyph.py).",
        "",
    ]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
