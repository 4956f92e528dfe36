"""Analyse a stereo video from Python and print each shot's depth budget use.

    python examples/analyze_in_python.py film_sbs.mp4 [--display tv-55] [--budget one-degree]
"""

import argparse

from comfortkit.geometry import DISPLAY_PRESETS
from comfortkit.pipeline import AnalysisSettings, analyze

parser = argparse.ArgumentParser()
parser.add_argument("video")
parser.add_argument("--display", default="tv-65", choices=list(DISPLAY_PRESETS))
parser.add_argument("--budget", default="sky")
args = parser.parse_args()

result = analyze(args.video, AnalysisSettings(display=DISPLAY_PRESETS[args.display], budget=args.budget))
print(f"{result.source.info.description}, layout {result.source.layout.name} ({result.source.layout_reason})")
for shot in result.shots:
    print(f"shot {shot.shot:3d} frames {shot.start_frame}-{shot.end_frame}: "
          f"{shot.disp_p1_pct:+.2f} .. {shot.disp_p99_pct:+.2f} %W ({shot.angle_p1_deg:+.2f} .. {shot.angle_p99_deg:+.2f} deg) "
          f"{shot.verdict}{': ' + '; '.join(shot.reasons) if shot.reasons else ''}")
