"""Where a film can be cut into segments that reproduce the single pass exactly, and how many to cut.

The video stream's packets are demuxed, not decoded; their timestamps give every frame's index (file order) and
the clean split points: keyframes that no earlier packet is shown after and no later packet before (closed GOPs).
Inputs that cannot be split so (two eye files, photos, MV-HEVC, timestamps off the frame grid, no clean keyframe)
raise SinglePass, saying why.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import av
import numpy as np

from comfortkit.errors import UserError
from comfortkit.io.mvhevc import MvhevcSource
from comfortkit.io.photos import PhotoSource
from comfortkit.io.source import StereoSource
from comfortkit.io.video import ON_GRID_TOLERANCE, coded_after, holds_promised
from comfortkit.runtime.threads import usable_cores

SEGMENT_DURATION_S = 60.0
"""Planned length of a segment: long enough that the seek and the extra frame cost little, short
enough that a lost worker loses little and the tasks balance across workers."""
SEGMENTS_PER_WORKER = 3
"""At least this many segments per worker, so a slow segment does not leave the others idle."""


@dataclass(frozen=True)
class Segment:
    """Frames ``first_frame`` … of one segment: ``pts`` are their timestamps (stream time base), then the
    next segment's first frame's (absent for the last segment)."""

    first_frame: int
    pts: tuple[int, ...]
    last: bool

    @property
    def frame_count(self) -> int:
        return len(self.pts) - (0 if self.last else 1)

    @property
    def name(self) -> str:
        return f"segment_{self.first_frame:07d}_{self.frame_count:07d}"


class SinglePass(Exception):
    """Why segments could not reproduce the single pass for this input (the message: a clause for a warning)."""


def plan_segments(source: StereoSource, count: int, starts: Iterable[int] | None = None) -> list[Segment]:
    """About ``count`` segments of the film (or starting at the frames ``starts``, each a clean split
    point); SinglePass, saying why, where segments could not reproduce the single pass exactly."""
    if isinstance(source, PhotoSource) or source.shot_starts is not None:
        raise SinglePass("stereo photos are not a video to cut at keyframes")
    if isinstance(source, MvhevcSource):
        raise SinglePass("its MV-HEVC second eye is decoded with the first, from the start")
    if type(source) is not StereoSource:
        raise SinglePass(f"segments do not know its kind of input ({type(source).__name__})")
    if source.right_info is not None:
        raise SinglePass("the eyes are in two files, which segments do not decode side by side")
    info = source.info
    with av.open(str(info.path)) as container:
        stream = container.streams.video[0]
        start_pts, time_base = stream.start_time or 0, float(stream.time_base)
        coded = [p for p in container.demux(stream) if p.size > 0]
        packets = [(p.pts, p.is_keyframe) for p in coded if not p.is_discard]  # discard: trimmed by the edit list
        last_dts = max((p.dts for p in coded if p.dts is not None), default=None)
    if not packets or any(pts is None for pts, _ in packets):
        raise SinglePass("its video packets carry no timestamps to number the frames by")
    shown = sorted(pts for pts, _ in packets)
    times_s = (np.array(shown, dtype=np.float64) - start_pts) * time_base
    periods = np.diff(times_s) * info.fps
    off_grid = np.abs(periods - 1.0) > ON_GRID_TOLERANCE
    if last_dts is not None and holds_promised(info, len(shown), times_s[-1], []):
        cut_frames = 0  # gaps a stream-copy cut left after its last packet lose nothing (decode_frames)
        for i in np.flatnonzero(off_grid & (np.abs(periods - np.round(periods)) <= ON_GRID_TOLERANCE)):
            if coded_after(times_s[i], (last_dts - start_pts) * time_base, cut_frames, 1.0 / info.fps):
                off_grid[i], cut_frames = False, cut_frames + int(round(periods[i])) - 1
    if len(set(shown)) != len(shown) or off_grid.any():
        raise SinglePass("its frame timestamps are off the frame grid (variable or doubled frames)")
    index_of = {pts: i for i, pts in enumerate(shown)}
    decode_order = [pts for pts, _ in packets]
    before_max = np.maximum.accumulate([-math.inf] + decode_order[:-1])
    after_min = np.minimum.accumulate(decode_order[::-1])[::-1]
    splits = sorted(
        index_of[pts] for j, (pts, key) in enumerate(packets) if key and before_max[j] < pts <= after_min[j]
    )
    splits = [s for s in splits if s > 0]
    if starts is not None:
        wanted = sorted(set(starts) - {0})
        unfit = [s for s in wanted if s not in splits]
        if unfit:
            raise UserError(
                f"Segments can start only at clean keyframes of '{info.path}' ({splits[:20]}…), not at frames {unfit}."
            )
        chosen = wanted
    elif not splits:
        raise SinglePass(
            f"its {len(shown)} frames have no clean keyframe after the first to start a segment at "
            "(one group of pictures, or open ones)"
        )
    else:
        targets = [round(k * len(shown) / count) for k in range(1, max(1, count))]
        chosen = sorted({min(splits, key=lambda s: abs(s - t)) for t in targets})
    bounds = [0, *chosen, len(shown)]
    return [Segment(a, tuple(shown[a : b + 1]), b == len(shown)) for a, b in zip(bounds, bounds[1:])]


CORES_PER_PASS = 2
"""Cores one analysis keeps busy: FFmpeg's threaded decoding and the matcher's thread (benchmarks/cluster_speed.py:
on 2 cores a second worker process only adds its own costs)."""


def default_workers() -> int:
    """``--workers`` when not given: one process per CORES_PER_PASS cores this process may use (1 on 2 cores)."""
    return max(1, usable_cores() // CORES_PER_PASS)


def segment_count(source: StereoSource, workers: int) -> int:
    """Segments for ``workers``: SEGMENTS_PER_WORKER each, more for a film longer than that many minutes."""
    return max(
        workers * SEGMENTS_PER_WORKER, math.ceil(source.info.frame_count / (SEGMENT_DURATION_S * source.info.fps))
    )
