"""Stereo pairs with ground-truth disparity: loaders, resizing and the signed ZDP shift.

Ground truth is float32 px at the pair's width, defined on the left view, NaN where unknown.
Formats: Middlebury PNG/PGM (stored value / scale, 0 = unknown), PFM (float, inf = unknown),
KITTI 16-bit PNG (value / 256, 0 = unknown); optional non-occlusion masks (Middlebury: 255 =
non-occluded). Many pairs at once: a folder in the shared layout or a CSV manifest.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from comfortkit.disparity import right_view_columns
from comfortkit.errors import UserError


@dataclass(frozen=True)
class StereoPair:
    """A rectified pair: uint8 RGB views HxWx3, signed ground truth (px, NaN unknown) and,
    when the dataset ships one, a non-occlusion mask (bool HxW, True = seen by both views)."""

    name: str
    left: np.ndarray
    right: np.ndarray
    disparity_px: np.ndarray | None = None
    nonoccluded: np.ndarray | None = None

    @property
    def width_px(self) -> int:
        return int(self.left.shape[1])


def _imread(path: str | Path, flags: int) -> np.ndarray | None:
    """``cv2.imread``, None for anything it cannot decode (it raises on some malformed headers instead)."""
    try:
        return cv2.imread(str(path), flags)
    except cv2.error:
        return None


def read_rgb(path: str | Path) -> np.ndarray:
    """An image file as uint8 RGB."""
    image = _imread(path, cv2.IMREAD_COLOR)
    if image is None:
        raise UserError(f"Cannot read an image from '{path}'; check that it exists and is PNG, JPEG, PPM or PGM.")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def read_pfm(path: str | Path) -> np.ndarray:
    """A PFM file (Middlebury 2014, SceneFlow) as float32, rows top-down."""
    with open(path, "rb") as f:
        header = f.readline().strip()
        if header not in (b"Pf", b"PF"):
            raise UserError(f"'{path}' is not a PFM file (header {header[:8]!r}).")
        try:
            width, height = (int(v) for v in f.readline().split())
            scale = float(f.readline().strip())
        except ValueError:
            raise UserError(
                f"PFM file '{path}' has a broken header (want 'Pf', then 'WIDTH HEIGHT', then the scale)."
            ) from None
        payload = f.read()
    channels = 3 if header == b"PF" else 1
    if width <= 0 or height <= 0 or not math.isfinite(scale) or scale == 0:
        raise UserError(f"PFM file '{path}' has a broken header ({width}x{height}, scale {scale}).")
    if len(payload) != 4 * width * height * channels:
        raise UserError(
            f"PFM file '{path}' holds {len(payload)} bytes of data, not the {4 * width * height * channels} its "
            f"{width}x{height} header promises (truncated or not a PFM)."
        )
    data = np.frombuffer(payload, dtype="<f4" if scale < 0 else ">f4")
    image = data.reshape(height, width, channels)[::-1, :, 0]
    return image.astype(np.float32)


def read_disparity(path: str | Path, scale: float | None = None) -> np.ndarray:
    """Ground-truth disparity (px, NaN unknown) from PFM, or an integer image divided by ``scale``.

    For integer images 0 means unknown (Middlebury 2001/2003, KITTI); KITTI is 16-bit with
    scale 256. ``scale`` is required for integer images and ignored for PFM.
    """
    path = Path(path)
    if not path.exists():
        raise UserError(f"Ground-truth file '{path}' does not exist.")
    if path.suffix.lower() == ".pfm":
        disparity = read_pfm(path)
        return np.where(np.isfinite(disparity), disparity, np.nan).astype(np.float32)
    stored = _imread(path, cv2.IMREAD_UNCHANGED)
    if stored is None:
        raise UserError(f"Cannot read ground truth from '{path}'.")
    if stored.ndim == 3:
        if not (stored == stored[..., :1]).all():
            raise UserError(
                f"Ground truth '{path}' is a colour image, not a disparity map (one channel of stored disparities)."
            )
        stored = stored[..., 0]
    if scale is None or not (math.isfinite(scale) and scale > 0):
        raise UserError(f"Give the scale of '{path}' (disparity px = stored value / scale, e.g. 4, 16 or 256).")
    return np.where(stored > 0, stored.astype(np.float32) / scale, np.nan).astype(np.float32)


def read_mask(path: str | Path) -> np.ndarray:
    """A non-occlusion mask image as bool: True where the value is 255 (Middlebury: 128 occluded, 0 unknown)."""
    stored = _imread(path, cv2.IMREAD_GRAYSCALE)
    if stored is None:
        raise UserError(f"Cannot read a mask from '{path}'; give an 8-bit PNG/PGM with 255 = non-occluded.")
    if not (stored == 255).any():
        raise UserError(
            f"Mask '{path}' marks no pixel as scored (255 = non-occluded); every error would be over nothing."
        )
    return stored == 255


def load_pair(
    left: str | Path,
    right: str | Path,
    disparity: str | Path | None = None,
    scale: float | None = None,
    name: str | None = None,
    mask: str | Path | None = None,
) -> StereoPair:
    """A pair from files; views, ground truth and mask must all be the same size."""
    left_rgb, right_rgb = read_rgb(left), read_rgb(right)
    if left_rgb.shape != right_rgb.shape:
        raise UserError(
            f"Left {left_rgb.shape[1]}x{left_rgb.shape[0]} and right {right_rgb.shape[1]}x{right_rgb.shape[0]} "
            "views differ in size."
        )
    gt = None if disparity is None else read_disparity(disparity, scale)
    nonoccluded = None if mask is None else read_mask(mask)
    for label, array in ((disparity, gt), (mask, nonoccluded)):
        if array is not None and array.shape != left_rgb.shape[:2]:
            raise UserError(
                f"'{label}' is {array.shape[1]}x{array.shape[0]}, the views {left_rgb.shape[1]}x{left_rgb.shape[0]}."
            )
    return StereoPair(name or Path(left).resolve().parent.name, left_rgb, right_rgb, gt, nonoccluded)


SHARED_PAIRS = {
    "tsukuba": ("disp_left_x16.pgm", 16.0),
    "venus": ("disp_left_x8.pgm", 8.0),
    "teddy": ("disp_left_x4.png", 4.0),
    "art": ("disp_left_x3.png", 3.0),
    "books": ("disp_left_x3.png", 3.0),
    "dolls": ("disp_left_x3.png", 3.0),
    "laundry": ("disp_left_x3.png", 3.0),
}
"""The Middlebury pairs laid out as ../shared/data/pairs/NAME/{left,right}.png + ground truth (2001/2003: tsukuba,
venus, teddy; 2005 third-size: art, books, dolls, laundry)."""


def load_shared_pair(folder: str | Path) -> StereoPair:
    """A pair in the shared data layout: left.png, right.png and the ground truth named in SHARED_PAIRS."""
    folder = Path(folder)
    gt_name, scale = SHARED_PAIRS[folder.name]
    return load_pair(folder / "left.png", folder / "right.png", folder / gt_name, scale, folder.name)


def load_shared_pairs(folder: str | Path) -> list[StereoPair]:
    """Every pair of the shared layout found in ``folder`` (subfolders named as in SHARED_PAIRS)."""
    found = [
        load_shared_pair(Path(folder) / name) for name in SHARED_PAIRS if (Path(folder) / name / "left.png").exists()
    ]
    if not found:
        raise UserError(f"'{folder}' holds none of the pair folders {', '.join(SHARED_PAIRS)}.")
    return found


MANIFEST_COLUMNS = ("name", "left", "right", "disparity", "scale", "mask")
"""CSV manifest header; paths relative to the manifest; ``scale`` empty for PFM, ``mask`` optional."""


def load_manifest(path: str | Path) -> list[StereoPair]:
    """The pairs listed in a CSV manifest with the columns MANIFEST_COLUMNS."""
    path = Path(path)
    base = path.parent
    try:
        text = path.read_bytes().decode("utf-8-sig")
        rows = list(csv.DictReader(io.StringIO(text, newline="")))
    except OSError as error:
        raise UserError(f"Cannot read manifest '{path}' ({error.strerror or error}).") from None
    except (UnicodeDecodeError, csv.Error) as error:
        raise UserError(f"Manifest '{path}' is not a UTF-8 CSV file ({error}).") from None
    if not rows or not {"left", "right", "disparity"} <= set(rows[0]):
        raise UserError(f"Manifest '{path}' needs a header with {', '.join(MANIFEST_COLUMNS)}.")
    pairs = []
    for line, row in enumerate(rows, start=2):
        if None in row or None in row.values():
            raise UserError(f"Manifest '{path}' line {line} does not have one value per header column.")
        try:
            scale = float(row["scale"]) if row.get("scale") else None
        except ValueError:
            raise UserError(f"Manifest '{path}' line {line}: scale '{row['scale']}' is not a number.") from None
        pairs.append(
            load_pair(
                base / row["left"],
                base / row["right"],
                base / row["disparity"],
                scale,
                row.get("name") or None,
                base / row["mask"] if row.get("mask") else None,
            )
        )
    return pairs


def motorcycle() -> StereoPair:
    """Middlebury 2014 motorcycle (741x500) from scikit-image's bundled data; inf -> NaN."""
    from skimage import data

    left, right, gt = data.stereo_motorcycle()
    return StereoPair("motorcycle", left, right, np.where(np.isfinite(gt), gt, np.nan).astype(np.float32))


def resize_pair(pair: StereoPair, width_px: int) -> StereoPair:
    """The pair scaled to ``width_px`` (aspect kept); disparities scale with the width.

    Views: area averaging down, cubic up. Ground truth and mask: nearest neighbour, so no
    value is invented at depth edges, pixel-centre aligned like the views (OpenCV's plain
    INTER_NEAREST samples floor(x / s), up to half a source pixel off the cubic-resized views).
    """
    height, width = pair.left.shape[:2]
    if width == width_px:
        return pair
    factor = width_px / width
    size = (width_px, max(1, int(round(height * factor))))
    interp = cv2.INTER_AREA if factor < 1 else cv2.INTER_CUBIC
    gt = mask = None
    if pair.disparity_px is not None:
        gt = cv2.resize(pair.disparity_px, size, interpolation=cv2.INTER_NEAREST_EXACT) * np.float32(factor)
    if pair.nonoccluded is not None:
        mask = cv2.resize(pair.nonoccluded.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST_EXACT) > 0
    return replace(
        pair,
        left=cv2.resize(pair.left, size, interpolation=interp),
        right=cv2.resize(pair.right, size, interpolation=interp),
        disparity_px=gt,
        nonoccluded=mask,
    )


def shift_image_x(image: np.ndarray, shift_px: float) -> np.ndarray:
    """The image moved right by ``shift_px`` (sub-pixel, bilinear), edges replicated."""
    matrix = np.array([[1, 0, shift_px], [0, 1, 0]], dtype=np.float32)
    return cv2.warpAffine(
        image, matrix, (image.shape[1], image.shape[0]), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
    )


def shift_zdp(pair: StereoPair, delta_px: float) -> StereoPair:
    """The seed paper's signed relabelling: move the right view right by Δ, so ``d' = d - Δ``.

    ``x_R' = x_R + Δ`` gives ``d' = x_L - x_R' = d - Δ``; Δ > 0 pushes the scene behind the screen.
    """
    gt = None if pair.disparity_px is None else pair.disparity_px - np.float32(delta_px)
    return replace(pair, right=shift_image_x(pair.right, delta_px), disparity_px=gt)


def visible_mask(disparity_px: np.ndarray, tolerance_px: float = 1.0) -> np.ndarray:
    """Left pixels whose ground-truth match is seen by the right view (bool HxW).

    A pixel is occluded when its match ``x - d`` falls outside the right view or when a pixel
    nearer the viewer (larger d) lands on the same right-view column: the ground truth is
    forward-warped to the right view keeping the largest disparity (a z-buffer), and a left
    pixel is visible when its own disparity is within ``tolerance_px`` of that winner.
    Unknown (NaN) pixels are not visible. For pairs shipped without a non-occlusion mask.
    """
    height, width = disparity_px.shape
    d = np.where(np.isfinite(disparity_px), disparity_px, -np.inf)
    x_right, inside = right_view_columns(disparity_px)
    rows = np.broadcast_to(np.arange(height)[:, None], d.shape)
    zbuffer = np.full((height, width), -np.inf)
    np.maximum.at(zbuffer, (rows[inside], x_right[inside]), d[inside])
    winner = np.full((height, width), np.inf)
    winner[inside] = zbuffer[rows[inside], x_right[inside]]
    return inside & (d >= winner - tolerance_px)
