"""Opening any stereo input: photos, multiview HEVC, two files, or one packed video whose layout is named, stated by
its container or detected from its pictures."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from comfortkit.errors import UserError
from comfortkit.io.layout import LAYOUTS, layout_by_name, packing_from_aspect
from comfortkit.io.layout_detection import (
    SAME_VIEW_MIN_CORRELATION,
    halves_scores,
    layout_from_metadata,
    metadata_contradiction,
    refuse_rotation,
)
from comfortkit.io.mvhevc import is_mvhevc, open_mvhevc
from comfortkit.io.photos import is_photo_input, open_photos
from comfortkit.io.source import StereoSource
from comfortkit.io.spherical import spherical_field_of_view
from comfortkit.io.video import VideoInfo, probe

MIN_EYE_VIEW_PX = (128, 72)
"""Smallest stored view of one eye (width, height) analysed. Below 128 px one pixel of disparity is
more than 0.78 %W, most of Sky's 1 %W front budget (the matchers are good to about 1 px), and the
default matcher's quarter-size range search would see under 32 px: views scaled up to the
matching width would measure the scaler, not the scene."""


def open_stereo(
    path: str | Path, layout: str = "auto", right: str | Path | None = None, swap_eyes: bool = False
) -> StereoSource:
    """Probe the input and settle its layout: named, from container metadata, or detected.

    Photos and multiview HEVC are recognised first. Detection compares the two halves of a few
    early frames (side by side and stacked): a stereo packing has two near-identical views; a mono
    video has neither and is refused. Container metadata is checked against the same comparison,
    and a strong disagreement is a warning. Rotated video and eye views below MIN_EYE_VIEW_PX are
    refused. Spherical metadata (VR180/360) gives the views' field of view.
    """
    if right is None and is_photo_input(path):
        return open_photos(path, layout, swap_eyes)
    source = settle_layout(probe(path), layout, right, swap_eyes)
    refuse_rotation(source.info)
    eye_w, eye_h = source.layout.stored_eye_size(source.info.frame_width, source.info.frame_height)
    if eye_w < MIN_EYE_VIEW_PX[0] or eye_h < MIN_EYE_VIEW_PX[1]:
        raise UserError(
            f"'{source.info.path}' holds {eye_w}x{eye_h} px per eye ({source.layout.name}), below the "
            f"{MIN_EYE_VIEW_PX[0]}x{MIN_EYE_VIEW_PX[1]} px minimum where one pixel of disparity is still "
            f"under 0.8 %W of the width."
        )
    if source.right_info is None and source.field_of_view is None:
        field_of_view = spherical_field_of_view(source.info.path)
        if field_of_view is not None:
            source = replace(source, field_of_view=field_of_view)
    return source


def settle_layout(info: VideoInfo, layout: str, right: str | Path | None, swap_eyes: bool) -> StereoSource:
    if right is None and layout in ("auto", "mv-hevc"):
        if is_mvhevc(info.path):
            return open_mvhevc(info, swap_eyes)
        if layout == "mv-hevc":
            raise UserError(f"'{info.path}' is not multiview HEVC (no second layer); choose another --layout.")
    if right is not None:
        right_info = probe(right)
        if (right_info.frame_width, right_info.frame_height) != (info.frame_width, info.frame_height):
            raise UserError(
                f"The left ({info.frame_width}x{info.frame_height}) and right "
                f"({right_info.frame_width}x{right_info.frame_height}) files differ in size."
            )
        return StereoSource(info, LAYOUTS["two-files"], swap_eyes, "two files", right_info)
    if layout != "auto":
        chosen = layout_by_name(layout)
        if chosen.name == "two-files":
            raise UserError("Layout two-files needs the right eye's file: pass --right FILE.")
        return StereoSource(info, chosen, swap_eyes, "given")
    if info.frame_width < MIN_EYE_VIEW_PX[0] or info.frame_height < MIN_EYE_VIEW_PX[1]:
        raise UserError(
            f"'{info.path}' is {info.frame_width}x{info.frame_height} px, smaller than one eye's "
            f"{MIN_EYE_VIEW_PX[0]}x{MIN_EYE_VIEW_PX[1]} px minimum."
        )
    from_metadata = layout_from_metadata(info.path)
    if from_metadata is not None:
        side_by_side, inverted, origin = from_metadata
        found = packing_from_aspect(side_by_side, info.frame_width, info.frame_height)
        reason, warning = f"container metadata ({origin})", metadata_contradiction(info, side_by_side, origin)
        return StereoSource(
            info, found, swap_eyes != inverted, reason + (f"; {warning}" if warning else ""), layout_warning=warning
        )
    scores = halves_scores(info)
    if scores is None:
        raise UserError(
            f"'{info.path}' shows no picture in its first seconds to detect the stereo layout from; pass --layout."
        )
    sbs, tab = scores
    best = max(sbs, tab)
    if best < SAME_VIEW_MIN_CORRELATION:
        raise UserError(
            f"'{info.path}' looks like mono video (its halves correlate at most {best:.2f}, "
            f"stereo views reach {SAME_VIEW_MIN_CORRELATION}); pass --layout if it is stereo."
        )
    found = packing_from_aspect(sbs >= tab, info.frame_width, info.frame_height)
    return StereoSource(info, found, swap_eyes, f"detected (halves correlate {best:.2f})")
