"""Re-position the zero-disparity plane of a stereo video with a recipe, from Python.

    python examples/reposition_in_python.py [film_sbs.mp4] [--recipe tv-sky] [--out film.reposition] [--dry-run]

Writes what `comfort reposition` writes (zdp.csv, the report, <stem>.sbs.mp4 and <stem>.anaglyph.mp4) and
prints each shot's disparity range before and after. Without a video it renders the built-in sample clip.
"""

import argparse
import tempfile
from pathlib import Path

import comfortkit

parser = argparse.ArgumentParser()
parser.add_argument("video", nargs="?", help="stereo video (default: the built-in sample clip)")
parser.add_argument("--recipe", default="tv-sky", help="recipe name (`comfort recipes`) or a .toml file")
parser.add_argument("--out", type=Path, help="output folder (default: ./<stem>.reposition)")
parser.add_argument("--dry-run", action="store_true", help="only the trajectory and the report, no video")
args = parser.parse_args()

recipe = comfortkit.load_recipe(args.recipe)
with tempfile.TemporaryDirectory() as folder:
    video = (
        args.video
        or comfortkit.synth.generate_clip(Path(folder) / "sample_hsbs.mp4", comfortkit.synth.SAMPLE_SHOTS).path
    )
    result = comfortkit.reposition(video, recipe, args.out, dry_run=args.dry_run)

trajectory = result.plan.trajectory
print(f"{recipe.name}: {recipe.display.describe()}, budget {recipe.limits.rule}; wrote {len(result.written)} files")


def pct_range(low_px, high_px) -> str:
    """A range in px at the per-eye width N, in %W."""
    n = trajectory.eye_width_px
    return f"{100 * low_px.min() / n:+.2f} .. {100 * high_px.max() / n:+.2f} %W"


for shot in result.analysis.shots:
    frames, samples = trajectory.shot == shot.shot, trajectory.sample_shot == shot.shot
    print(
        f"shot {shot.shot:3d}: shift {pct_range(trajectory.shift_px[frames], trajectory.shift_px[frames])}; "
        f"p1..p99 {pct_range(trajectory.lo_before_px[samples], trajectory.hi_before_px[samples])} before, "
        f"{pct_range(trajectory.lo_after_px[samples], trajectory.hi_after_px[samples])} after"
    )
