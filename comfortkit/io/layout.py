"""Stereo frame packings: how two eyes share one coded frame, and how to take them apart.

Per-eye *unsqueezed* size is what disparity is measured at (docs/science.md §1): a half-SBS
1920x1080 frame holds two 960x1080 views that are shown 1920 px wide each.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from comfortkit.choices import lookup

if TYPE_CHECKING:
    import numpy as np


@dataclass(frozen=True)
class Layout:
    """A packing: views side by side (columns=2) or stacked (rows=2); squeezed views are shown stretched."""

    name: str
    columns: int
    rows: int
    squeezed: bool
    description: str

    @property
    def one_view_per_frame(self) -> bool:
        """Each coded frame holds one eye (two files, MV-HEVC layers): nothing to split."""
        return self.columns == 1 and self.rows == 1

    def stored_eye_size(self, frame_width: int, frame_height: int) -> tuple[int, int]:
        """(width, height) of one eye as coded in the frame."""
        return frame_width // self.columns, frame_height // self.rows

    def eye_size(self, frame_width: int, frame_height: int) -> tuple[int, int]:
        """(width, height) of one eye as shown: the per-eye unsqueezed size."""
        width, height = self.stored_eye_size(frame_width, frame_height)
        if self.squeezed:
            width, height = width * self.columns, height * self.rows
        return width, height

    def frame_size(self, eye_width: int, eye_height: int) -> tuple[int, int]:
        """(width, height) of the packed frame holding two eyes of this unsqueezed size (inverse of eye_size)."""
        if self.squeezed:
            return eye_width, eye_height
        return eye_width * self.columns, eye_height * self.rows

    def split(self, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(first, second) views of an HxWxC frame as stored (not unsqueezed)."""
        height, width = frame.shape[:2]
        if self.columns == 2:
            half = width // 2
            return frame[:, :half], frame[:, half : 2 * half]
        if self.rows == 2:
            half = height // 2
            return frame[:half], frame[half : 2 * half]
        raise ValueError(f"layout {self.name} holds one view per frame")

    def pack(self, first: np.ndarray, second: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`split`."""
        import numpy as np  # here, not at the top: LAYOUTS is read by `comfort --help`, which must stay cheap

        if self.columns == 2:
            return np.concatenate([first, second], axis=1)
        if self.rows == 2:
            return np.concatenate([first, second], axis=0)
        raise ValueError(f"layout {self.name} holds one view per frame")


LAYOUTS: dict[str, Layout] = {
    layout.name: layout
    for layout in (
        Layout("sbs", 2, 1, False, "full side-by-side: each eye is half the frame width, shown as is"),
        Layout("hsbs", 2, 1, True, "half side-by-side: each eye squeezed to half width, shown at full frame width"),
        Layout("tab", 1, 2, False, "full top-bottom: each eye is half the frame height, shown as is"),
        Layout("htab", 1, 2, True, "half top-bottom: each eye squeezed to half height, shown at full frame height"),
        Layout("two-files", 1, 1, False, "one file per eye (--right)"),
        Layout("mv-hevc", 1, 1, False, "multiview HEVC (Apple spatial video): one layer per eye in one stream"),
    )
}


PACKINGS: tuple[str, ...] = tuple(name for name, layout in LAYOUTS.items() if not layout.one_view_per_frame)
"""The layouts that hold both eyes in one frame (what an output or a photo can be packed as)."""


def layout_by_name(name: str) -> Layout:
    return lookup(LAYOUTS, name, "layout", also=("auto",))


def packing_from_aspect(side_by_side: bool, frame_width: int, frame_height: int) -> Layout:
    """Full or half packing judged from the shape of one stored view.

    A stored SBS view narrower than 1.2:1 is squeezed (960x1080 in a 1920x1080 frame); a stored
    TAB view wider than 2.5:1 is squeezed (1920x540). 2:1 TAB views are full (360° equirect).
    """
    if side_by_side:
        return LAYOUTS["hsbs"] if (frame_width / 2) / frame_height < 1.2 else LAYOUTS["sbs"]
    return LAYOUTS["htab"] if frame_width / (frame_height / 2) > 2.5 else LAYOUTS["tab"]
