"""One film as keyframe-aligned segments analysed independently, merged into exactly the single pass's decode record.

Plan (client, cheap): the video stream's packets are demuxed, not decoded; their timestamps give every
frame's index (file order) and the clean split points: keyframes that no earlier packet is shown after
and no later packet before (closed GOPs). Each segment decodes from its keyframe (a seek) through the
first frame of the next segment, so the between-frame signals of that frame (the cut detector's change
score, the eyes' vertical motion) are measured against their true previous frame; the merge takes that
frame's signals from the segment before and replays PySceneDetect's shortest-shot filter over the whole
film (``shots.cuts_from_changes``), so no cut is lost or doubled at a boundary. Segments that do not fit
this exactly (two eye files, photos, timestamps off the frame grid, no clean keyframe to split at, a decode
error) fall back to the single pass (``pipeline._decode_and_match``), saying why in the record's warnings.

Workers only read the input and return records; the client writes the cache (per-frame entries and one
record per finished segment, so a rerun redoes only missing segments) and the outputs.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

import av
import numpy as np

from comfortkit import __version__
from comfortkit.comfort.frame_stats import FrameStats
from comfortkit.decode_record import DecodeRecord
from comfortkit.disparity import SearchRange
from comfortkit.errors import UserError
from comfortkit.io.video import (
    ON_GRID_TOLERANCE,
    DecodedFrame,
    DecodeLog,
    StereoSource,
    VideoInfo,
    _coded_after,
    _holds_promised,
    _log_missing_tail,
)
from comfortkit.qc import pipeline as qc
from comfortkit.qc.frame import FrameQC
from comfortkit.sampling import store_held
from comfortkit.shots import CutDetector, cuts_from_changes

SEGMENT_DURATION_S = 60.0
"""Planned length of a segment: long enough that the seek and the extra frame cost little, short
enough that a lost worker loses little and the tasks balance across workers."""
SEGMENTS_PER_WORKER = 3
"""At least this many segments per worker, so a slow segment does not leave the others idle."""
POOL_ATTEMPTS = 2
"""Process pools a segment is tried in: a pool whose worker process dies is broken, its unfinished segments
are rerun in a fresh one (a segment that kills its worker each time is reported, not retried forever)."""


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


@dataclass(frozen=True)
class SegmentTask:
    """What a worker needs: the opened source (paths every worker can read), the settings, the matcher's
    search range (px) and the analysed frames the client already has."""

    source: StereoSource
    settings: object  # pipeline.AnalysisSettings (not imported: pipeline imports this module lazily)
    search: SearchRange
    segment: Segment
    cached: frozenset[int] = frozenset()


@dataclass
class SegmentRecord:
    """A segment's share of the decode record (JSON-ready, cached as is), the frames it matched and those it held
    (frame, time (s), frame matched; sampling.py)."""

    decode: dict
    matched: list[tuple[FrameStats, np.ndarray, np.ndarray, FrameQC | None]] = field(default_factory=list)
    held: list[tuple[int, float, int]] = field(default_factory=list)


class SinglePass(Exception):
    """Why segments could not reproduce the single pass for this input (the message: a clause for a warning)."""


def plan_segments(source: StereoSource, count: int, starts: Iterable[int] | None = None) -> list[Segment]:
    """About ``count`` segments of the film (or starting at the frames ``starts``, each a clean split
    point); SinglePass, saying why, where segments could not reproduce the single pass exactly."""
    from comfortkit.io.mvhevc import MvhevcSource
    from comfortkit.io.photos import PhotoSource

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
    if last_dts is not None and _holds_promised(info, len(shown), times_s[-1], []):
        cut_frames = 0  # gaps a stream-copy cut left after its last packet lose nothing (decode_frames)
        for i in np.flatnonzero(off_grid & (np.abs(periods - np.round(periods)) <= ON_GRID_TOLERANCE)):
            if _coded_after(times_s[i], (last_dts - start_pts) * time_base, cut_frames, 1.0 / info.fps):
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
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return max(1, cores // CORES_PER_PASS)


def segment_count(source: StereoSource, workers: int) -> int:
    """Segments for ``workers``: SEGMENTS_PER_WORKER each, more for a film longer than that many minutes."""
    return max(
        workers * SEGMENTS_PER_WORKER, math.ceil(source.info.frame_count / (SEGMENT_DURATION_S * source.info.fps))
    )


def analyse_segment(task: SegmentTask) -> SegmentRecord:
    """Decode one segment and measure it as the single pass does (runs on a worker; writes nothing)."""
    from comfortkit.pipeline import _create_matcher, _cut_view, _eye_views, _match_frame, analysed_frame, still_frames

    source, settings, segment = task.source, task.settings, task.segment
    fps = source.info.fps
    changes = CutDetector.changes(fps, settings.cut_threshold)
    signals = qc.EyeSignals(source.eye_width_px, source.eye_height_px) if settings.qc else None
    still = still_frames(source, settings)
    matcher = _create_matcher(settings)
    collected = _Collected()
    times_s, errors, held = [], [], []
    last_time_s = None
    for decoded in _segment_frames(source.info, segment, errors):
        changes.feed(decoded.index, _cut_view(source, decoded))
        own = decoded.index < segment.first_frame + segment.frame_count
        due = own and analysed_frame(decoded.index, fps, settings.analysis_fps)
        matched_for = _eye_views(source, decoded, signals, still, due)
        if due and decoded.index not in task.cached:
            if matched_for is not None:
                held.append((decoded.index, decoded.time_s, matched_for))
            else:
                _match_frame(source, decoded, matcher, task.search, settings.matching_width_px, collected, settings.qc)
        if own:
            times_s.append(round(decoded.time_s, 6))
            last_time_s = decoded.time_s
    record = {
        "first_frame": segment.first_frame,
        "frame_count": segment.frame_count,
        "frame_times_s": times_s,
        "last_time_s": last_time_s,
        "changed_frames": changes.cut_frames,
        "errors": errors,
        "eye_signals": signals.record() if signals else None,
    }
    return SegmentRecord(record, collected.frames, held)


class _Collected:
    """Stands in for the cache on a worker: keeps what ``pipeline._match_frame`` stores, for the client."""

    def __init__(self):
        self.frames: list[tuple[FrameStats, np.ndarray, np.ndarray, FrameQC | None]] = []

    def store_frame(
        self, stats: FrameStats, thumbnail_rgb: np.ndarray, disparity_pct: np.ndarray, qc: FrameQC | None = None
    ) -> None:
        self.frames.append((stats, thumbnail_rgb, disparity_pct, qc))


def _segment_frames(info: VideoInfo, segment: Segment, errors: list[str]) -> Iterator[DecodedFrame]:
    """The segment's frames and the next one's first, numbered by the plan, timed as ``decode_frames`` does."""
    index_of = {pts: segment.first_frame + i for i, pts in enumerate(segment.pts)}
    found = 0
    with av.open(str(info.path)) as container:
        stream = container.streams.video[0]
        stream.thread_type = "AUTO"
        start_pts, time_base = stream.start_time or 0, float(stream.time_base)
        if segment.first_frame > 0:
            container.seek(segment.pts[0], stream=stream, backward=True, any_frame=False)
        try:
            for packet in container.demux(stream):
                for frame in packet.decode():
                    if frame.pts in index_of:
                        found += 1
                        yield DecodedFrame(index_of[frame.pts], (frame.pts - start_pts) * time_base, frame)
                    if frame.pts is not None and frame.pts >= segment.pts[-1]:
                        break
                else:
                    continue
                break
        except av.error.FFmpegError as error:
            errors.append(str(error))
    if found != len(segment.pts):
        errors.append(f"segment at frame {segment.first_frame} decoded {found} of its {len(segment.pts)} frames")


def merge_segments(records: list[dict], info: VideoInfo) -> DecodeRecord | None:
    """The single pass's decode record from the segments' (None if one met a decode error)."""
    records = sorted(records, key=lambda r: r["first_frame"])
    if any(r["errors"] for r in records):
        return None
    times_s, changed = [], set()
    signals = None if records[0]["eye_signals"] is None else {name: [] for name in records[0]["eye_signals"]}
    carried = None  # the signals of a segment's first frame, measured by the segment before
    for record in records:
        own = record["frame_count"]
        times_s += record["frame_times_s"]
        changed.update(
            record["changed_frames"]
        )  # a segment's first frame has no change score (its previous frame is the segment before's)
        if signals is not None:
            rows = record["eye_signals"]
            for name, values in rows.items():
                signals[name] += ([carried[name]] if carried else values[:1]) + values[1:own]
            carried = {name: values[own] for name, values in rows.items()} if len(rows["frames"]) > own else None
    frames = list(range(len(times_s)))
    log = DecodeLog()
    step_s = 1.0 / info.fps
    _log_missing_tail(info, len(times_s), records[-1]["last_time_s"] + step_s, step_s, log)
    return DecodeRecord(
        frame_count=len(times_s),
        frame_times_s=times_s,
        cut_frames=cuts_from_changes(info.fps, frames, changed),
        errors=log.errors,
        missing_frames=[tuple(run) for run in log.missing_frames],
        comfortkit=__version__,
        eye_signals=signals,
    )


@dataclass(frozen=True)
class SegmentedDecode:
    """``pipeline.analyze``'s decode pass as segments: on ``workers`` local processes, or on the Dask
    cluster at ``scheduler`` (cluster.py); ``starts`` fixes where segments begin (clean keyframes)."""

    workers: int = 1
    scheduler: str | None = None
    starts: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.workers, int) and self.workers >= 1):
            raise UserError(f"--workers must be a whole number of processes >= 1, not {self.workers}.")

    def __call__(
        self,
        source: StereoSource,
        settings,
        matcher,
        search: SearchRange,
        cache,
        measured: dict[int, tuple[FrameStats, FrameQC | None]],
        on_frame: Callable[[int, int], None] | None,
    ) -> DecodeRecord:
        from comfortkit.pipeline import _decode_and_match, analysed_frame

        def single_pass(reason: str) -> DecodeRecord:
            record = _decode_and_match(source, settings, matcher, search, cache, measured, on_frame)
            note = f"analysed in one pass, not in segments: {reason}"
            return replace(record, warnings=[*record.warnings, note])

        try:
            plan = plan_segments(source, segment_count(source, self.workers), self.starts)
        except SinglePass as reason:
            return single_pass(str(reason))
        fps, total = source.info.fps, sum(s.frame_count for s in plan)
        records, tasks = [], []
        for segment in plan:
            analysed = [
                i
                for i in range(segment.first_frame, segment.first_frame + segment.frame_count)
                if analysed_frame(i, fps, settings.analysis_fps)
            ]
            cached = {i: entry for i in analysed if (entry := cache.load_frame(i, settings.qc)) is not None}
            measured.update(cached)
            record = cache.load_segment(segment.name)
            if record is not None and len(cached) == len(analysed):
                records.append(record)  # finished by an earlier run
            else:
                tasks.append(SegmentTask(source, settings, search, segment, frozenset(cached)))
        done = sum(r["frame_count"] for r in records)
        for result in self._run(tasks, source.info.path):
            for stats_, thumbnail, disparity_pct, frame_qc in result.matched:
                cache.store_frame(stats_, thumbnail, disparity_pct, frame_qc)
                measured[stats_.frame] = (stats_, frame_qc)
            store_held(result.held, measured, cache)
            cache.store_segment(
                f"segment_{result.decode['first_frame']:07d}_{result.decode['frame_count']:07d}", result.decode
            )
            records.append(result.decode)
            done += result.decode["frame_count"]
            if on_frame:
                on_frame(done, total)
        merged = merge_segments(records, source.info)
        if merged is None:
            first = min((r for r in records if r["errors"]), key=lambda r: r["first_frame"])
            return single_pass(
                f"the segment at frame {first['first_frame']} met a decode error ({first['errors'][0]}), "
                "so the film was decoded again"
            )
        return merged

    def _run(self, tasks: list[SegmentTask], path: Path) -> Iterator[SegmentRecord]:
        """Records as the tasks finish (in any order); ``path``, the input's, for a message."""
        if self.scheduler is not None:
            from comfortkit.cluster import run_on_cluster

            yield from run_on_cluster(self.scheduler, analyse_segment, tasks)
        elif self.workers == 1 or len(tasks) <= 1:
            yield from map(analyse_segment, tasks)
        else:
            yield from _run_in_pools(tasks, self.workers, path)


def _segment_to_file(task: SegmentTask, folder: str) -> str:
    """``analyse_segment`` on a pool worker, its record pickled into ``folder``; the path goes back.

    A worker killed while it sends a result can leave a partial message in the pool's result pipe, on
    which the pool then waits for ever instead of reporting it broken; a path is shorter than the pipe's
    atomic write size (PIPE_BUF, 4 KiB on Linux), so it arrives whole or not at all.
    """
    import pickle
    import tempfile

    record = analyse_segment(task)
    with tempfile.NamedTemporaryFile(dir=folder, suffix=".pickle", delete=False) as f:
        pickle.dump(record, f, protocol=pickle.HIGHEST_PROTOCOL)
    return f.name


def _run_in_pools(tasks: list[SegmentTask], workers: int, path: Path) -> Iterator[SegmentRecord]:
    """Records of ``tasks`` on a pool of ``workers`` processes, as they finish; the tasks of a pool broken by a
    process that died (killed by a signal, out of memory) are rerun in a fresh pool, up to POOL_ATTEMPTS pools."""
    import pickle
    import tempfile
    from concurrent.futures.process import BrokenProcessPool

    from comfortkit.interrupts import as_completed, deferred
    from comfortkit.pools import process_pool

    with tempfile.TemporaryDirectory(prefix="comfortkit-segments-") as folder:
        for _ in range(POOL_ATTEMPTS):
            futures = {}
            with process_pool(min(workers, len(tasks))) as pool:
                with contextlib.suppress(BrokenProcessPool), deferred():  # broken: the ones not submitted are lost too
                    for task in tasks:
                        futures[pool.submit(_segment_to_file, task, folder)] = task
                lost = tasks[len(futures) :]
                for future in as_completed(futures):
                    try:
                        record_path = Path(future.result())
                    except BrokenProcessPool:
                        lost.append(futures[future])
                        continue
                    with open(record_path, "rb") as f:
                        result = pickle.load(f)
                    record_path.unlink()
                    yield result
            if not lost:
                return
            tasks = sorted(lost, key=lambda task: task.segment.first_frame)
    raise UserError(
        f"A worker process died (killed by a signal or out of memory) in each of {POOL_ATTEMPTS} process pools, "
        f"leaving {len(tasks)} segment(s) of '{path}' unanalysed; rerun with fewer --workers (the finished "
        "segments are kept in the cache)."
    )
