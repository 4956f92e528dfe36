"""Save the result files of `comfort analyze` and `comfort reposition --dry-run` on the sample and the shared clip,
or compare two saved sets, so a refactoring can show that it changed no result.

    python benchmarks/outputs_unchanged.py save /tmp/before      # on the old code
    python benchmarks/outputs_unchanged.py save /tmp/after       # on the new code
    python benchmarks/outputs_unchanged.py compare /tmp/before /tmp/after

Saved: every file each command writes (tables, JSON, pictures, the HTML report, the editor's files). Compared byte
for byte (PNGs whose bytes differ are decoded and compared pixel for pixel), except summary.json's "versions", and,
in the text files, the run's temporary folder (the sample is rendered into one) and the version string. Each run uses
its own new cache folder, so nothing is reused from an earlier run.
Run with PYTHONPATH pointing at another checkout to save that checkout's outputs.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SHARED_CLIP = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "video" / "gvr_congo_TB360.mp4"
TEXT_SUFFIXES = {".csv", ".json", ".html", ".otio", ".edl", ".txt"}


def runs(clip: Path) -> dict[str, list[str]]:
    """Name -> `comfort` arguments (the output folder and cache are added)."""
    return {
        "sample": ["analyze", "--sample"],
        "congo": ["analyze", str(clip)],
        "congo_reposition": ["reposition", str(clip), "--dry-run"],
    }


def save(folder: Path, clip: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name, arguments in runs(clip).items():
        with tempfile.TemporaryDirectory(prefix="outputs-unchanged-") as work:
            out = Path(work) / "out"
            command = [
                sys.executable,
                "-m",
                "comfortkit",
                *arguments,
                "-o",
                str(out),
                "--cache-dir",
                str(Path(work) / "cache"),
            ]
            print(" ".join(command), flush=True)
            # run from the temporary folder: from the repository root, `-m` would import the working tree's package
            # ahead of the checkout PYTHONPATH names
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL, cwd=work)
            for file in sorted(p for p in out.rglob("*") if p.is_file()):
                target = folder / name / file.relative_to(out)
                target.parent.mkdir(parents=True, exist_ok=True)
                if file.suffix in TEXT_SUFFIXES:  # the temporary folder named as it is in any later run
                    target.write_text(file.read_text(encoding="utf-8").replace(work, "WORK"), encoding="utf-8")
                else:
                    shutil.copy(file, target)


def _comparable(path: Path) -> bytes:
    if path.name == "summary.json":
        summary = json.loads(path.read_text())
        summary.pop("versions", None)
        return json.dumps(summary, indent=2).encode()
    if path.suffix in TEXT_SUFFIXES:
        text = path.read_text(encoding="utf-8")
        return re.sub(r"comfortkit[ =:]*\d+\.\d+\.\d+\S*", "comfortkit VERSION", text).encode()
    return path.read_bytes()


def _same_pixels(before: Path, after: Path, relative: Path) -> bool:
    """Whether two PNGs decode to the same pixels (an encoder setting changes the bytes, not the picture)."""
    import cv2
    import numpy as np

    a, b = (cv2.imread(str(folder / relative), cv2.IMREAD_UNCHANGED) for folder in (before, after))
    return a is not None and b is not None and a.shape == b.shape and bool(np.array_equal(a, b))


def compare(before: Path, after: Path) -> int:
    different = 0
    files = sorted(p.relative_to(before) for p in before.rglob("*") if p.is_file())
    for relative in files:
        same = (after / relative).exists() and _comparable(before / relative) == _comparable(after / relative)
        if (
            not same
            and relative.suffix == ".png"
            and (after / relative).exists()
            and _same_pixels(before, after, relative)
        ):
            print(f"pixels same (PNG bytes differ)  {relative}")
            continue
        print(f"{'same' if same else 'DIFFERENT'}  {relative}")
        different += not same
    missing = sorted({p.relative_to(after) for p in after.rglob("*") if p.is_file()} - set(files))
    for relative in missing:
        print(f"DIFFERENT  {relative} (only in {after})")
    return 1 if different or missing else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="action", required=True)
    saving = sub.add_parser("save")
    saving.add_argument("folder", type=Path)
    saving.add_argument("--clip", type=Path, default=SHARED_CLIP)
    comparing = sub.add_parser("compare")
    comparing.add_argument("before", type=Path)
    comparing.add_argument("after", type=Path)
    args = parser.parse_args()
    if args.action == "save":
        save(args.folder, args.clip.resolve())
        return 0
    return compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
