"""Stereo pairs with ground truth found on disk, read lazily: pair folders, SceneFlow and KITTI layouts.

- Pair folder: ``left.*``/``right.*`` (or Middlebury's ``im0``/``im1``) beside a ground truth
  ``disp*.pfm`` (float px, inf unknown) or ``disp*_x<S>.png|pgm`` (value / S, 0 unknown), e.g.
  ../shared/data/pairs/teddy or a Middlebury 2014 scene (``disp0GT.pfm``, ``disp0.pfm``).
- SceneFlow: ``ROOT/frames_{cleanpass,finalpass}/**/left/*.png`` with ``.../right/`` and
  ``ROOT/disparity/**/left/*.pfm`` at the same relative path.
- KITTI 2012/2015: ``ROOT/image_2/*_10.png``, ``image_3/``, ``disp_occ_0/`` (or ``disp_occ/``), value / 256.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from comfortkit.errors import UserError
from comfortkit.io.pairs import StereoPair, load_pair

IMAGE_SUFFIXES = (".png", ".ppm", ".pgm", ".jpg", ".jpeg")
VIEW_STEMS = (("left", "right"), ("im0", "im1"), ("im2", "im6"))


@dataclass(frozen=True)
class PairFiles:
    left: Path
    right: Path
    disparity: Path
    scale: float | None
    name: str

    def load(self) -> StereoPair:
        return load_pair(self.left, self.right, self.disparity, self.scale, self.name)


class LazyPairs(Sequence[StereoPair]):
    """StereoPairs read from disk on each access (no cache: a SceneFlow-sized set stays on disk)."""

    def __init__(self, files: list[PairFiles]):
        self.files = files

    def __len__(self) -> int:
        return len(self.files)

    # Sequence's slice overload is left out: a slice is not supported (a list of PairFiles has no load)
    def __getitem__(self, index: int) -> StereoPair:  # type: ignore[override]
        return self.files[index].load()


def find_pairs(roots: Sequence[str | Path]) -> LazyPairs:
    """Every pair with ground truth under ``roots``, in a stable order."""
    files: list[PairFiles] = []
    for root in map(Path, roots):
        if not root.exists():
            raise UserError(f"Training data folder '{root}' does not exist.")
        found = _sceneflow(root) or _kitti(root) or _pair_folders(root)
        if not found:
            raise UserError(
                f"No stereo pairs with ground truth under '{root}' (see `comfort train --help` for the layouts)."
            )
        files += found
    return LazyPairs(files)


def _sceneflow(root: Path) -> list[PairFiles]:
    found = []
    for frames in sorted(root.glob("frames_*pass")):
        for left in sorted(frames.rglob("left/*.png")):
            relative = left.relative_to(frames)
            disparity = root / "disparity" / relative.with_suffix(".pfm")
            right = left.parent.parent / "right" / left.name
            if disparity.exists() and right.exists():
                found.append(PairFiles(left, right, disparity, None, f"{frames.name}/{relative.with_suffix('')}"))
    return found


def _kitti(root: Path) -> list[PairFiles]:
    truth = next((root / name for name in ("disp_occ_0", "disp_occ") if (root / name).is_dir()), None)
    if truth is None or not (root / "image_2").is_dir():
        return []
    return [
        PairFiles(root / "image_2" / gt.name, root / "image_3" / gt.name, gt, 256.0, gt.stem)
        for gt in sorted(truth.glob("*_10.png"))
        if (root / "image_3" / gt.name).exists()
    ]


def _pair_folders(root: Path) -> list[PairFiles]:
    found = []
    for folder in sorted({root, *(p for p in root.rglob("*") if p.is_dir())}):
        views = _views(folder)
        truth = _ground_truth(folder)
        if views and truth:
            found.append(PairFiles(*views, *truth, folder.name))
    return found


def _views(folder: Path) -> tuple[Path, Path] | None:
    for left_stem, right_stem in VIEW_STEMS:
        for suffix in IMAGE_SUFFIXES:
            left, right = folder / f"{left_stem}{suffix}", folder / f"{right_stem}{suffix}"
            if left.exists() and right.exists():
                return left, right
    return None


def _ground_truth(folder: Path) -> tuple[Path, float | None] | None:
    """The left view's ground truth: PFM first (``disp0GT`` before ``disp0``), else an image with ``_x<scale>``."""
    candidates = sorted(folder.glob("disp*"), key=lambda p: (p.suffix.lower() != ".pfm", "GT" not in p.stem, p.name))
    for path in candidates:
        if path.suffix.lower() == ".pfm" and not path.stem.startswith("disp1"):
            return path, None
        scale = re.search(r"_x(\d+(?:\.\d+)?)$", path.stem)
        if scale and path.suffix.lower() in (".png", ".pgm"):
            return path, float(scale.group(1))
    return None
