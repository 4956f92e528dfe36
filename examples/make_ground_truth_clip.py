"""Render a stereo clip with exact signed ground truth from the shipped Middlebury pairs.

    python examples/make_ground_truth_clip.py [clip_hsbs.mp4] [--eye-width-px 960]

Three shots (cuts at frames 48 and 96); the ZDP shift Δ (px at the 960-px eye width) puts
tsukuba around the screen, pushes venus back over its shot, and leaves teddy deep in front.
Prints the true per-frame p1/p99 (%W) so a matcher's report can be checked against them.
"""

import argparse

import comfortkit

parser = argparse.ArgumentParser()
parser.add_argument("out", nargs="?", default="clip_hsbs.mp4", help="the clip to write")
parser.add_argument("--eye-width-px", type=int, default=960, help="per-eye width (the height follows at 16:9)")
args = parser.parse_args()

ShotSpec = comfortkit.synth.ShotSpec
clip = comfortkit.synth.generate_clip(
    args.out,
    [ShotSpec("tsukuba", 48, 22.0), ShotSpec("venus", 48, 30.0, 50.0), ShotSpec("teddy", 48, 40.0)],
    eye_width_px=args.eye_width_px,
    eye_height_px=args.eye_width_px * 9 // 16,
)
print(f"wrote {clip.path}; cuts at {clip.cut_frames}")
for truth in clip.truth[::12]:
    print(
        f"frame {truth.frame:4d} shot {truth.shot}: p1 {truth.disp_p1_pct:+.2f} %W, p99 {truth.disp_p99_pct:+.2f} %W, "
        f"behind {100 * truth.behind_share:.0f} %"
    )
