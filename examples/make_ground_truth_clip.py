"""Render a stereo clip with exact signed ground truth from the shipped Middlebury pairs.

    python examples/make_ground_truth_clip.py clip_hsbs.mp4

Three shots (cuts at frames 48 and 96); the ZDP shift Δ (px at the 960-px eye width) puts
tsukuba around the screen, pushes venus back over its shot, and leaves teddy deep in front.
Prints the true per-frame p1/p99 (%W) so a matcher's report can be checked against them.
"""

import sys

from comfortkit.synth import ShotSpec, generate_clip

clip = generate_clip(sys.argv[1] if len(sys.argv) > 1 else "clip_hsbs.mp4",
                     [ShotSpec("tsukuba", 48, 22.0), ShotSpec("venus", 48, 30.0, 50.0), ShotSpec("teddy", 48, 40.0)])
print(f"wrote {clip.path}; cuts at {clip.cut_frames}")
for truth in clip.truth[::12]:
    print(f"frame {truth.frame:4d} shot {truth.shot}: p1 {truth.disp_p1_pct:+.2f} %W, p99 {truth.disp_p99_pct:+.2f} %W, "
          f"behind {100 * truth.behind_share:.0f} %")
