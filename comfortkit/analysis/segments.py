"""One film as keyframe-aligned segments analysed independently, merged into exactly the single pass's decode record.

Plan (client, cheap): the video stream's packets are demuxed, not decoded; their timestamps give every
frame's index (file order) and the clean split points: keyframes that no earlier packet is shown after
and no later packet before (closed GOPs). Each segment decodes from its keyframe (a seek) through the
first frame of the next segment, so the between-frame signals of that frame (the cut detector's change
score, the eyes' vertical motion) are measured against their true previous frame; the merge takes that
frame's signals from the segment before and replays PySceneDetect's shortest-shot filter over the whole
film (``shots.cuts_from_changes``), so no cut is lost or doubled at a boundary. Segments that do not fit
this exactly (two eye files, photos, timestamps off the frame grid, no clean keyframe to split at, a decode
error) fall back to the single pass (``frame_pass.decode_and_match``), saying why in the record's warnings.

Workers only read the input and return records; the client writes the cache (per-frame entries and one
record per finished segment, so a rerun redoes only missing segments) and the outputs.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path

import av
import numpy as np

from comfortkit.analysis.cache import AnalysisCache
from comfortkit.analysis.decode_record import DecodeRecord
from comfortkit.analysis.frame_pass import Measured, cut_view, decode_and_match, eye_views, match_frame, still_frames
from comfortkit.analysis.sampling import store_held
from comfortkit.analysis.segment_plan import Segment, SinglePass, plan_segments, segment_count
from comfortkit.analysis.settings import AnalysisSettings, analysed_frame, create_matcher
from comfortkit.analysis.shots import CutDetector, cuts_from_changes
from comfortkit.comfort.frame_stats import FrameStats
from comfortkit.disparity import SearchRange
from comfortkit.errors import UserError
from comfortkit.io.source import StereoSource
from comfortkit.io.video import (
    DecodedFrame,
    DecodeLog,
    VideoInfo,
    log_missing_tail,
)
from comfortkit.matchers.base import Matcher
from comfortkit.qc.frame import FrameQC
from comfortkit.qc.motion import EyeSignals
from comfortkit.runtime.interrupts import as_completed, deferred
from comfortkit.runtime.pools import process_pool
from comfortkit.version import package_version

POOL_ATTEMPTS = 2
"""Process pools a segment is tried in: a pool whose worker process dies is broken, its unfinished segments
are rerun in a fresh one (a segment that kills its worker each time is reported, not retried forever)."""


@dataclass(frozen=True)
class SegmentTask:
    """What a worker needs: the opened source (paths every worker can read), the settings, the matcher's
    search range (px) and the analysed frames the client already has."""

    source: StereoSource
    settings: AnalysisSettings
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


def analyse_segment(task: SegmentTask) -> SegmentRecord:
    """Decode one segment and measure it as the single pass does (runs on a worker; writes nothing)."""
    source, settings, segment = task.source, task.settings, task.segment
    fps = source.info.fps
    changes = CutDetector.changes(fps, settings.cut_threshold)
    signals = EyeSignals(source.eye_width_px, source.eye_height_px) if settings.qc else None
    still = still_frames(source, settings)
    matcher = create_matcher(settings)
    collected = _Collected()
    times_s: list[float] = []
    errors: list[str] = []
    held: list[tuple[int, float, int]] = []
    last_time_s = None
    for decoded in _segment_frames(source.info, segment, errors):
        changes.feed(decoded.index, cut_view(source, decoded))
        own = decoded.index < segment.first_frame + segment.frame_count
        due = own and analysed_frame(decoded.index, fps, settings.analysis_fps)
        matched_for = eye_views(source, decoded, signals, still, due)
        if due and decoded.index not in task.cached:
            if matched_for is not None:
                held.append((decoded.index, decoded.time_s, matched_for))
            else:
                match_frame(source, decoded, matcher, task.search, settings.matching_width_px, collected, settings.qc)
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
    """Stands in for the cache on a worker: keeps what ``frame_pass.match_frame`` stores, for the client."""

    def __init__(self) -> None:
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
        assert stream.time_base is not None  # libavformat gives every demuxed stream a time base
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
    signals: dict[str, list] | None = (
        None if records[0]["eye_signals"] is None else {name: [] for name in records[0]["eye_signals"]}
    )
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
    log_missing_tail(info, len(times_s), records[-1]["last_time_s"] + step_s, step_s, log)
    return DecodeRecord(
        frame_count=len(times_s),
        frame_times_s=times_s,
        cut_frames=cuts_from_changes(info.fps, frames, changed),
        errors=log.errors,
        missing_frames=[(first, last) for first, last in log.missing_frames],
        comfortkit=package_version(),
        eye_signals=signals,
    )


@dataclass(frozen=True)
class SegmentedDecode:
    """``analysis.run.analyze``'s decode pass as segments: on ``workers`` local processes, or on the Dask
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
        settings: AnalysisSettings,
        matcher: Matcher,
        search: SearchRange,
        cache: AnalysisCache,
        measured: Measured,
        on_frame: Callable[[int, int], None] | None,
    ) -> DecodeRecord:
        def single_pass(reason: str) -> DecodeRecord:
            record = decode_and_match(source, settings, matcher, search, cache, measured, on_frame)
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
            from comfortkit.analysis.cluster import run_on_cluster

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
