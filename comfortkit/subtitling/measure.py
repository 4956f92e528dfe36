"""The picture under every cue, every frame it is shown: one decode pass that matches each frame a cue is on (not
only the frames the analysis sampled) and takes the p99 disparity of the valid pixels inside the cue's box, and in
the same box at the top of the frame (where --move-cues may put it)."""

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
from comfortkit.subtitling.cues import Box, Cue
from comfortkit.subtitling.placement import TOP_MARGIN, CueFrames

MIN_VALID_SHARE = 0.05
"""A box whose valid (consistency-checked) pixels are fewer than this share is not measured on that frame."""
MATCH_AHEAD = 2
"""Frames matched on the worker thread ahead of the decoder."""


def cue_frames(cue: Cue, fps: float, frame_count: int) -> np.ndarray:
    """The film frames ``cue`` is shown on: those whose display starts within [start, end) (s)."""
    first = max(0, math.ceil(cue.start_s * fps - 1e-6))
    last = min(frame_count - 1, math.ceil(cue.end_s * fps - 1e-6) - 1)
    return np.arange(first, last + 1)


def box_front_pct(disparity_px: np.ndarray, valid: np.ndarray, box: Box, width_px: int) -> float:
    """The p99 disparity (%W) of the valid pixels inside ``box``; NaN below MIN_VALID_SHARE of them."""
    x, y, w, h = box.px(disparity_px.shape[1], disparity_px.shape[0])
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
) -> tuple[list[CueFrames], list[str]]:
    """Every cue's per-frame front (%W) in its box and at the top; the decode errors met. ``on_frame(done, total)``
    counts the frames matched."""
    fps = source.info.fps
    frames = [cue_frames(cue, fps, frame_count) for cue in cues]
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
        disparity = matcher.match(left, right, search)
        found = []
        for index in active[decoded.index]:
            box = cues[index].box
            found.append(
                (
                    index,
                    box_front_pct(disparity.px, disparity.valid, box, disparity.width_px),
                    box_front_pct(disparity.px, disparity.valid, box.at_top(TOP_MARGIN), disparity.width_px),
                )
            )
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
