"""Stereo photos: MPO, JPS, PNS, plain side-by-side / top-bottom images, or a folder of them (one shot each).

- MPO (CIPA DC-007 multi-picture JPEG): the first two individual images, left viewpoint first
  (read with Pillow).
- JPS / PNS (JPEG / PNG stereo): side by side and **cross-eyed** by default (right view on the
  left). A JPS ``_JPSJPS_`` APP3 descriptor, when present, is honoured: its layout (side by side or
  over-under), half-width/half-height flags and the left-field-first flag.
- Any other image: two views packed side by side or top-bottom, left first (parallel). ``--layout``
  names the packing; ``auto`` compares the halves as for video.

Photos become a StereoSource whose "frames" are the photos (1 per second of nominal time), with a
cut before every photo, so each photo is a shot of one report.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import av
import cv2
import numpy as np

from comfortkit.choices import spelled_out
from comfortkit.errors import UserError
from comfortkit.io.layout import LAYOUTS, PACKINGS, Layout, layout_by_name, packing_from_aspect
from comfortkit.io.layout_detection import SAME_VIEW_MIN_CORRELATION, halves_alike
from comfortkit.io.source import StereoSource
from comfortkit.io.video import DecodedFrame, DecodeLog, VideoInfo

PHOTO_SUFFIXES = {
    ".mpo": "mpo",
    ".jps": "jps",
    ".pns": "pns",
    ".png": "image",
    ".jpg": "image",
    ".jpeg": "image",
    ".tif": "image",
    ".tiff": "image",
    ".webp": "image",
}
"""File suffixes read as stereo photos, and the format each means."""
PHOTO_LAYOUT = Layout("photos", 1, 1, False, "stereo photos: each photo's two views, one shot per photo")

_JPS_MARKER = b"_JPSJPS_"
_JPS_STEREO, _JPS_SIDE_BY_SIDE, _JPS_OVER_UNDER = 0x01, 0x02, 0x03
_JPS_HALF_HEIGHT, _JPS_HALF_WIDTH, _JPS_LEFT_FIRST = 0x010000, 0x020000, 0x040000
"""JPS stereoscopic descriptor (big-endian 32 bits): media type (bits 0-7), layout (8-15), flags (16-23)."""


def is_photo_input(path: str | Path) -> bool:
    """A folder, or a file whose suffix is a photo format."""
    path = Path(path)
    return path.is_dir() or path.suffix.lower() in PHOTO_SUFFIXES


@dataclass(frozen=True)
class JpsDescriptor:
    """What a JPS header says: packing, squeeze and eye order."""

    side_by_side: bool
    half_width: bool
    half_height: bool
    left_first: bool

    @classmethod
    def parse(cls, value: int) -> JpsDescriptor | None:
        if value & 0xFF != _JPS_STEREO or (value >> 8) & 0xFF not in (_JPS_SIDE_BY_SIDE, _JPS_OVER_UNDER):
            return None
        return cls(
            (value >> 8) & 0xFF == _JPS_SIDE_BY_SIDE,
            bool(value & _JPS_HALF_WIDTH),
            bool(value & _JPS_HALF_HEIGHT),
            bool(value & _JPS_LEFT_FIRST),
        )

    def encode(self) -> int:
        layout = _JPS_SIDE_BY_SIDE if self.side_by_side else _JPS_OVER_UNDER
        return (
            _JPS_STEREO
            | layout << 8
            | _JPS_HALF_WIDTH * self.half_width
            | _JPS_HALF_HEIGHT * self.half_height
            | _JPS_LEFT_FIRST * self.left_first
        )


def jps_descriptor(data: bytes) -> JpsDescriptor | None:
    """The ``_JPSJPS_`` APP3 descriptor of a JPEG file's bytes, or None (segments scanned up to the image data)."""
    offset = 2
    while offset + 4 <= len(data) and data[offset] == 0xFF:
        marker, length = data[offset + 1], struct.unpack_from(">H", data, offset + 2)[0]
        payload = data[offset + 4 : offset + 2 + length]
        if marker == 0xE3 and payload.startswith(_JPS_MARKER) and len(payload) >= 14:
            return JpsDescriptor.parse(struct.unpack_from(">I", payload, 10)[0])
        if marker == 0xDA:  # start of scan: no more headers
            return None
        offset += 2 + length
    return None


def with_jps_descriptor(jpeg: bytes, descriptor: JpsDescriptor) -> bytes:
    """JPEG bytes with a JPS APP3 descriptor segment inserted after SOI."""
    payload = _JPS_MARKER + struct.pack(">HI", 4, descriptor.encode())
    return jpeg[:2] + b"\xff\xe3" + struct.pack(">H", len(payload) + 2) + payload + jpeg[2:]


def _decode_image(path: Path) -> np.ndarray:
    image = cv2.imdecode(np.frombuffer(path.read_bytes(), np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise UserError(f"'{path}' is not an image that can be read.")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def _unpacked(image: np.ndarray, layout: Layout) -> tuple[np.ndarray, np.ndarray]:
    """(first, second) views of a packed image at their unsqueezed size."""
    first, second = layout.split(image)
    if layout.squeezed:
        height, width = first.shape[:2]
        size = (width * layout.columns, height * layout.rows)
        first, second = (cv2.resize(v, size, interpolation=cv2.INTER_CUBIC) for v in (first, second))
    return first, second


def _detected_packing(image: np.ndarray, path: Path) -> Layout:
    gray = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    height, width = gray.shape
    sbs = halves_alike(gray[:, : width // 2], gray[:, width // 2 : 2 * (width // 2)])
    tab = halves_alike(gray[: height // 2], gray[height // 2 : 2 * (height // 2)])
    if max(sbs, tab) < SAME_VIEW_MIN_CORRELATION:
        raise UserError(
            f"'{path}' does not look like a stereo pair (its halves correlate at most {max(sbs, tab):.2f}); "
            "pass --layout if it is one."
        )
    return packing_from_aspect(sbs >= tab, width, height)


def read_photo(path: Path, layout: str = "auto") -> tuple[np.ndarray, np.ndarray, str]:
    """(left, right, how) RGB views of one stereo photo; how says where the packing and eye order came from."""
    kind = PHOTO_SUFFIXES.get(path.suffix.lower())
    if kind == "mpo":
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as image:
                if getattr(image, "n_frames", 1) < 2:
                    raise UserError(
                        f"'{path}' holds {getattr(image, 'n_frames', 1)} picture; an MPO stereo photo holds two."
                    )
                views = []
                for index in (0, 1):
                    image.seek(index)
                    views.append(np.asarray(image.convert("RGB")))
        except (OSError, UnidentifiedImageError):
            raise UserError(f"'{path}' is not an MPO file that can be read.") from None
        if views[0].shape != views[1].shape:
            raise UserError(
                f"The two pictures of '{path}' differ in size ({views[0].shape[1]}x{views[0].shape[0]} "
                f"and {views[1].shape[1]}x{views[1].shape[0]})."
            )
        return views[0], views[1], "MPO: first picture is the left eye (CIPA DC-007)"
    image = _decode_image(path)
    if kind in ("jps", "pns"):
        header = jps_descriptor(path.read_bytes()) if kind == "jps" else None
        if header is None:
            right, left = _unpacked(image, LAYOUTS["sbs"])
            return (
                left,
                right,
                f"{kind.upper()}: cross-eyed side by side (right view on the left), the format's default",
            )
        packing = LAYOUTS[
            ("h" if (header.half_width if header.side_by_side else header.half_height) else "")
            + ("sbs" if header.side_by_side else "tab")
        ]
        first, second = _unpacked(image, packing)
        how = f"JPS header: {packing.name}, {'left' if header.left_first else 'right'} view first"
        return (first, second, how) if header.left_first else (second, first, how)
    packing = _detected_packing(image, path) if layout == "auto" else layout_by_name(layout)
    if packing.one_view_per_frame:
        raise UserError(f"--layout {packing.name} does not apply to a photo; choose {spelled_out(PACKINGS)}.")
    first, second = _unpacked(image, packing)
    return (
        first,
        second,
        f"{packing.name} image, left view first ({'given' if layout != 'auto' else 'halves compared'})",
    )


def photo_files(path: Path) -> list[Path]:
    """The photo itself, or a folder's photos in name order; a UserError when there is none."""
    if not path.exists():
        raise UserError(f"Input '{path}' does not exist.")
    if path.is_file():
        return [path]
    files = sorted(p for p in path.iterdir() if p.is_file() and p.suffix.lower() in PHOTO_SUFFIXES)
    if not files:
        raise UserError(f"Folder '{path}' holds no stereo photo ({', '.join(sorted(PHOTO_SUFFIXES))}).")
    return files


@dataclass(frozen=True)
class PhotoSource(StereoSource):
    """Stereo photos as a source: photo ``i`` is frame ``i`` at ``i`` s, and a shot of its own."""

    files: tuple[Path, ...] = ()
    requested_layout: str = "auto"
    eyes_how: tuple[str, ...] = ()

    def frames(self, log_: DecodeLog) -> Iterator[DecodedFrame]:
        for index, path in enumerate(self.files):
            try:
                left, right, _ = read_photo(path, self.requested_layout)
            except UserError as error:
                log_.errors.append(str(error))
                continue
            yield DecodedFrame(
                index,
                float(index),
                av.VideoFrame.from_ndarray(np.ascontiguousarray(left), format="rgb24"),
                av.VideoFrame.from_ndarray(np.ascontiguousarray(right), format="rgb24"),
            )

    def format_details(self) -> dict:
        return {
            "photos": [
                {"frame": i, "file": str(p), "read_as": how}
                for i, (p, how) in enumerate(zip(self.files, self.eyes_how))
            ]
        }


def open_photos(path: str | Path, layout: str = "auto", swap_eyes: bool = False) -> PhotoSource:
    """Every photo read once up front (format, packing, eye order checked before any matching)."""
    path = Path(path)
    files = photo_files(path)
    views = [read_photo(f, layout) for f in files]
    width, height = views[0][0].shape[1], views[0][0].shape[0]
    kinds = sorted({PHOTO_SUFFIXES[f.suffix.lower()] for f in files})
    info = VideoInfo(path, width, height, 1.0, len(files), float(len(files)), "+".join(kinds), 0)
    reason = views[0][2] if len(files) == 1 else f"{len(files)} stereo photos ({', '.join(kinds)})"
    return PhotoSource(
        info,
        PHOTO_LAYOUT,
        swap_eyes,
        reason,
        shot_starts=tuple(range(1, len(files))),
        files=tuple(files),
        requested_layout=layout,
        eyes_how=tuple(v[2] for v in views),
    )


def write_photo(target: Path, kind: str, left: np.ndarray, right: np.ndarray) -> Path:
    """A stereo photo written atomically in format ``kind``: MPO (left first), JPS/PNS (cross-eyed side by
    side, the formats' default, no header), or a parallel side-by-side PNG for a plain image."""
    from comfortkit.runtime.writing import atomic_path

    with atomic_path(target) as temporary:
        if kind == "mpo":
            from PIL import Image

            Image.fromarray(left).save(
                temporary, format="MPO", save_all=True, append_images=[Image.fromarray(right)], quality=95
            )
        else:
            packed = np.concatenate([right, left] if kind in ("jps", "pns") else [left, right], axis=1)
            encoding = (".jpg", [cv2.IMWRITE_JPEG_QUALITY, 95]) if kind == "jps" else (".png", [])
            temporary.write_bytes(
                cv2.imencode(encoding[0], cv2.cvtColor(packed, cv2.COLOR_RGB2BGR), encoding[1])[1].tobytes()
            )
    return target


def repositioned_name(path: Path) -> str:
    """Output file name of a repositioned photo: same format, ``.sbs.png`` for a plain packed image."""
    kind = PHOTO_SUFFIXES[path.suffix.lower()]
    return f"{path.stem}.repositioned{path.suffix if kind != 'image' else '.sbs.png'}"
