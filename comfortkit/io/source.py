"""A stereo video ready to read: the file(s), the packing, eye order, and its frames as each eye's view."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from comfortkit.display import ContentFieldOfView
from comfortkit.io.frames import frame_to_rgb, is_deep
from comfortkit.io.layout import Layout
from comfortkit.io.video import DecodedFrame, DecodeLog, VideoInfo, decode_frames


@dataclass(frozen=True)
class StereoSource:
    """A stereo video ready to read: the file(s), the packing, eye order and how it was decided."""

    info: VideoInfo
    layout: Layout
    swap_eyes: bool
    layout_reason: str
    right_info: VideoInfo | None = None
    layout_warning: str | None = None
    """Set when the container's stereo metadata and the pictures disagree."""
    field_of_view: ContentFieldOfView | None = None
    """What one eye's image covers, where the file says (spatial video hfov, spherical projection)."""
    shot_starts: tuple[int, ...] | None = None
    """First frame of each new shot when the input fixes them (a folder of photos), else None: detected."""

    @property
    def warnings(self) -> tuple[str, ...]:
        """What the reader could not settle from the file (e.g. which view is which eye)."""
        return ()

    def format_details(self) -> dict:
        """Format-specific facts for summary.json's layout block (spatial metadata, ...)."""
        return {}

    @property
    def eye_width_px(self) -> int:
        """Per-eye unsqueezed width N: the width disparity is measured at."""
        return self.layout.eye_size(self.info.frame_width, self.info.frame_height)[0]

    @property
    def eye_height_px(self) -> int:
        return self.layout.eye_size(self.info.frame_width, self.info.frame_height)[1]

    def frames(self, log_: DecodeLog) -> Iterator[DecodedFrame]:
        """Decoded frames; in two-file mode each carries the right eye's frame of the same index."""
        left = decode_frames(self.info, log_)
        if self.right_info is None:
            yield from left
            return
        right = decode_frames(self.right_info, log_)
        pending: DecodedFrame | None = None
        for frame in left:
            while pending is None or pending.index < frame.index:
                pending = next(right, None)
                if pending is None:
                    log_.errors.append(f"the right-eye file ends before frame {frame.index}")
                    return
            if pending.index == frame.index:
                yield DecodedFrame(frame.index, frame.time_s, frame.frame, pending.frame)

    def views_rgb(self, decoded: DecodedFrame, width: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) RGB views, unsqueezed; scaled to ``width`` (per-eye aspect kept) if given.

        Without ``width`` the views come at the per-eye unsqueezed size N x H.
        """
        eye_w, eye_h = self.eye_width_px, self.eye_height_px
        out_w = width or eye_w
        out_h = max(2, int(round(eye_h * out_w / eye_w)))
        if decoded.right_frame is not None:
            first = frame_to_rgb(decoded.frame, out_w, out_h)
            second = frame_to_rgb(decoded.right_frame, out_w, out_h)
        else:
            packed = frame_to_rgb(decoded.frame, out_w * self.layout.columns, out_h * self.layout.rows)
            first, second = self.layout.split(packed)
        return self.eyes(first, second)

    def stored_views(self, decoded: DecodedFrame) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) RGB views as coded in the file (squeezed views stay squeezed): uint8, or uint16
        (``rgb48le``) for samples deeper than 8 bits, which the packed output keeps."""
        rgb = "rgb48le" if is_deep(decoded.frame) else "rgb24"
        if decoded.right_frame is not None:
            first, second = decoded.frame.to_ndarray(format=rgb), decoded.right_frame.to_ndarray(format=rgb)
        else:
            first, second = self.layout.split(decoded.frame.to_ndarray(format=rgb))
        return self.eyes(first, second)

    def eyes(self, first: np.ndarray, second: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) of two views in stored order: the first view is the right eye with --swap-eyes."""
        return (second, first) if self.swap_eyes else (first, second)

    @property
    def input_paths(self) -> list[Path]:
        """The files read: the video (or the left eye's), and the right eye's when each eye is its own file."""
        return [self.info.path] + ([self.right_info.path] if self.right_info else [])
