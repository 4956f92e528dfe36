"""Analyse a stereo video from Python and print each shot's depth budget use.

    python examples/analyze_in_python.py [film_sbs.mp4] [--display tv-55] [--budget one-degree]
    python examples/analyze_in_python.py film_sbs.mp4 --screen-width-m 1.2 --viewing-distance-m 2.5

Without a video it renders the built-in sample clip (the shipped Middlebury pairs, exact ground truth)
into a temporary folder, as `comfort analyze --sample` does.
"""

import argparse
import tempfile
from pathlib import Path

import comfortkit

parser = argparse.ArgumentParser()
parser.add_argument("video", nargs="?", help="stereo video (default: the built-in sample clip)")
parser.add_argument("--display", default="tv-65", help="display preset (`comfort displays`)")
parser.add_argument("--screen-width-m", type=float, help="your own display instead of a preset: screen width (m)")
parser.add_argument("--viewing-distance-m", type=float, default=2.5, help="with --screen-width-m: viewing distance (m)")
parser.add_argument("--budget", default="sky")
parser.add_argument("--analysis-fps", type=float, default=2.0, help="frames per second of video that are matched")
args = parser.parse_args()

display = (
    comfortkit.Display("my screen", args.screen_width_m, args.viewing_distance_m)
    if args.screen_width_m
    else args.display
)
with tempfile.TemporaryDirectory() as folder:
    video = (
        args.video
        or comfortkit.synth.generate_clip(Path(folder) / "sample_hsbs.mp4", comfortkit.synth.SAMPLE_SHOTS).path
    )
    result = comfortkit.analyze(video, display=display, budget=args.budget, analysis_fps=args.analysis_fps)

print(
    f"{result.source.info.description}, layout {result.source.layout.name} ({result.source.layout_reason}); "
    f"{result.display.describe()}, budget {result.limits.rule}"
)
for shot in result.shots:
    print(
        f"shot {shot.shot:3d} frames {shot.start_frame}-{shot.end_frame}: "
        f"{shot.disp_p1_pct:+.2f} .. {shot.disp_p99_pct:+.2f} %W "
        f"({shot.angle_p1_deg:+.2f} .. {shot.angle_p99_deg:+.2f} deg) "
        f"{shot.verdict}{': ' + '; '.join(shot.reasons) if shot.reasons else ''}"
    )
