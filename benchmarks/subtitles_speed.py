"""How long `comfort subtitles` takes beside `comfort analyze` on a 1080p half-SBS film, in one run.

    python benchmarks/subtitles_speed.py [--seconds 24]

The film: the shipped pairs in turn, 3 s shots (1920x1080 half-SBS H.264, 24 fps; kept in benchmarks/.clips), and an
SRT of two-line cues 2.5 s long every 3 s, spanning the cuts (so every cue is split and 5/6 of the frames carry one).
Timed, each as a subprocess with one cache: decode to RGB (PyAV, every frame); `comfort analyze` with an empty cache;
`comfort subtitles` after it (the analysis from the cache; every frame a cue is on matched in the band of its box);
and `comfort subtitles --burn` (the same plus the re-render). Results: benchmarks/results/subtitles_speed.md.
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
from datetime import date
from pathlib import Path

from measuring import decode_seconds, load_average

HERE = Path(__file__).resolve().parent
PAIRS = (("teddy", 45.0), ("venus", 60.0), ("tsukuba", 40.0))
SHOT_S, CUE_S, FPS = 3.0, 2.5, 24.0


def film(seconds: float) -> Path:
    from comfortkit.groundtruth.synth import ShotSpec, generate_clip

    path = HERE / ".clips" / f"subtitles_hsbs_1080p_{seconds:g}s.mp4"
    if not path.exists():
        shots = [
            ShotSpec(*PAIRS[i % len(PAIRS)][:1], int(SHOT_S * FPS), PAIRS[i % len(PAIRS)][1])
            for i in range(int(seconds / SHOT_S))
        ]
        generate_clip(path, shots, eye_width_px=1920, eye_height_px=1080, layout="hsbs", fps=FPS, crf=17)
    return path


def subtitles(path: Path, seconds: float) -> Path:
    stamp = lambda s: f"{int(s) // 3600:02d}:{int(s) // 60 % 60:02d}:{int(s) % 60:02d},{round(s % 1 * 1000):03d}"  # noqa: E731
    blocks, start, number = [], 1.5, 1
    while start + CUE_S < seconds:
        blocks.append(
            f"{number}\n{stamp(start)} --> {stamp(start + CUE_S)}\nCue {number}, a line of dialogue\n"
            "and its second line\n"
        )
        start, number = start + SHOT_S, number + 1
    path.write_text("\n".join(blocks))
    return path


def timed(arguments: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(arguments, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=24.0)
    parser.add_argument("--out", type=Path, default=HERE / "results")
    args = parser.parse_args()
    clip = film(args.seconds)
    work = Path(tempfile.mkdtemp(prefix="comfortkit-subtitles-"))
    try:
        srt = subtitles(work / "film.srt", args.seconds)
        cues = srt.read_text().count(" --> ")
        load_before = load_average()
        decode_s, frames = decode_seconds(clip, to_rgb=True)
        comfort = [sys.executable, "-m", "comfortkit"]
        cache = ["--cache-dir", str(work / "cache")]
        analyze_s = timed([*comfort, "analyze", str(clip), *cache, "-o", str(work / "analysis")])
        subtitles_s = timed([*comfort, "subtitles", str(clip), str(srt), *cache, "-o", str(work / "subs")])
        burn_s = timed([*comfort, "subtitles", str(clip), str(srt), *cache, "-o", str(work / "burn"), "--burn"])
        load_after = load_average()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    table = [
        "| step | wall s | / decode to RGB |",
        "|---|---|---|",
        f"| decode to RGB (PyAV) | {decode_s:.1f} | 1.00 |",
        f"| `comfort analyze`, empty cache | {analyze_s:.1f} | {analyze_s / decode_s:.2f} |",
        f"| `comfort subtitles`, analysis cached | {subtitles_s:.1f} | {subtitles_s / decode_s:.2f} |",
        f"| `comfort subtitles --burn`, analysis cached | {burn_s:.1f} | {burn_s / decode_s:.2f} |",
    ]
    text = "\n".join(
        [
            "# Subtitles in depth: speed (benchmarks/subtitles_speed.py)",
            "",
            f"{date.today().isoformat()}; {platform.machine()}, {os.cpu_count()} cores, CPython "
            f"{platform.python_version()}, no GPU; load average {load_before} before, {load_after} after (shared "
            "machine). Command: `python benchmarks/subtitles_speed.py"
            f"{'' if args.seconds == 24 else f' --seconds {args.seconds:g}'}`.",
            "",
            f"Film: {clip.name}, {frames} frames ({frames / FPS:.0f} s), 1920x1080 half-SBS H.264; {cues} two-line "
            f"cues of {CUE_S} s, each across a cut.",
            "",
            *table,
            "",
            f"The cue pass (subtitles less its start-up and cached analysis) matches {cues * int(CUE_S * FPS)} frames.",
            "",
        ]
    )
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "subtitles_speed.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
