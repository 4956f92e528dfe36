"""The picture under every cue, every frame it is shown: one decode pass that matches each frame a cue is on (not
only the frames the analysis sampled) and takes the p99 disparity of the valid pixels inside the cue's box, and with
``move_cues`` in the same box at the top of the frame.

Only the band of rows the frame's boxes cover (with STRIP_PAD of context above and below) is matched: the eyes are
rectified, so a row's matches lie on the same row, and a band a quarter of the frame high matches in about a quarter
of the time (c2f at 640 px: 15 ms for a 96-row band, 54 ms for the whole 360-row frame).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator

import numpy as np

from comfortkit.disparity import SearchRange
from comfortkit.io.source import DecodedFrame, DecodeLog, StereoSource
from comfortkit.matchers.base import Matcher
from comfortkit.runtime.interrupts import check
from comfortkit.runtime.threads import mapped_ahead
from comfortkit.subtitling.cues import Cue
from comfortkit.subtitling.placement import TOP_MARGIN, CueFrames

MIN_VALID_SHARE = 0.05
"""A box whose valid (consistency-checked) pixels are fewer than this share is not measured on that frame."""
MATCH_AHEAD = 2
"""Frames matched on the worker thread ahead of the decoder."""
STRIP_PAD = 0.06
"""Rows of context matched above and below the boxes, as a fraction of the frame height (at least 16 px)."""
WHOLE_FRAME = 0.7
"""Boxes spanning more than this fraction of the height: the whole frame is matched."""


def box_front_pct(
    disparity_px: np.ndarray, valid: np.ndarray, rectangle: tuple[int, int, int, int], width_px: int
) -> float:
    """The p99 disparity (%W of ``width_px``) of the valid pixels inside ``rectangle`` (x, y, w, h px of the
    disparity map); NaN below MIN_VALID_SHARE of them."""
    x, y, w, h = rectangle
    inside = disparity_px[y : y + h, x : x + w][valid[y : y + h, x : x + w]]
    if inside.size < MIN_VALID_SHARE * w * h or inside.size == 0:
        return math.nan
    return float(np.percentile(inside, 99)) * 100.0 / width_px


def measure_cues(
    source: StereoSource,
    cues: list[Cue],
    frame_count: int,
    matcher: Matcher,
    search: SearchRange,
    width_px: int,
    on_frame: Callable[[int, int], None] | None = None,
    move_cues: bool = False,
) -> tuple[list[CueFrames], list[str]]:
    """Every cue's per-frame front (%W) in its box (and with ``move_cues`` at the top, else NaN); the decode errors
    met. ``on_frame(done, total)`` counts the frames matched."""
    fps = source.info.fps
    frames = [cue.frames(fps, frame_count) for cue in cues]
    wanted = np.unique(np.concatenate(frames)) if frames else np.array([], dtype=int)
    last_wanted = int(wanted[-1]) if len(wanted) else -1
    wanted_set = set(wanted.tolist())
    active: dict[int, list[int]] = {}
    for index, span in enumerate(frames):
        for frame in span.tolist():
            active.setdefault(frame, []).append(index)
    fronts = [np.full(len(span), math.nan) for span in frames]
    tops = [np.full(len(span), math.nan) for span in frames]
    log = DecodeLog()

    def due() -> Iterator[DecodedFrame]:
        for decoded in source.frames(log):
            if decoded.index > last_wanted:
                return
            if decoded.index in wanted_set:
                yield decoded
            check()

    def match(decoded: DecodedFrame) -> tuple[int, list[tuple[int, float, float]]]:
        left, right = source.views_rgb(decoded, width_px)
        height = left.shape[0]
        boxes = [(index, cues[index].box) for index in active[decoded.index]]
        rectangles = [
            (index, box.px(width_px, height), box.at_top(TOP_MARGIN).px(width_px, height) if move_cues else None)
            for index, box in boxes
        ]
        top, bottom = band(
            [r for _, bottom_box, top_box in rectangles for r in (bottom_box, top_box) if r is not None], height
        )
        disparity = matcher.match(left[top:bottom], right[top:bottom], search)
        found = []
        for index, rectangle, top_rectangle in rectangles:
            front = box_front_pct(disparity.px, disparity.valid, _moved_up(rectangle, top), width_px)
            at_top = (
                box_front_pct(disparity.px, disparity.valid, _moved_up(top_rectangle, top), width_px)
                if top_rectangle is not None
                else math.nan
            )
            found.append((index, front, at_top))
        return decoded.index, found

    done = 0
    with contextlib.closing(mapped_ahead(match, due(), MATCH_AHEAD, "comfortkit-cues")) as matched:
        for frame, found in matched:
            for index, front, top in found:
                position = int(np.searchsorted(frames[index], frame))
                fronts[index][position], tops[index][position] = front, top
            done += 1
            if on_frame:
                on_frame(done, len(wanted))
    measured = [CueFrames(cue, span, front, top) for cue, span, front, top in zip(cues, frames, fronts, tops)]
    return measured, log.errors


def band(rectangles: list[tuple[int, int, int, int]], height: int) -> tuple[int, int]:
    """The rows to match (first, end) for ``rectangles`` (x, y, w, h px) on a frame ``height`` rows high: their
    span with STRIP_PAD of context each side, or the whole frame where that is most of it."""
    pad = max(16, int(round(STRIP_PAD * height)))
    top = max(0, min(y for _, y, _, _ in rectangles) - pad)
    bottom = min(height, max(y + h for _, y, _, h in rectangles) + pad)
    return (0, height) if bottom - top > WHOLE_FRAME * height else (top, bottom)


def _moved_up(rectangle: tuple[int, int, int, int], rows: int) -> tuple[int, int, int, int]:
    x, y, w, h = rectangle
    return x, y - rows, w, h
