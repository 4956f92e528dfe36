"""One decode pass over the video: every frame feeds the cut detector (shrunk) and the QC eye signals on a views
thread, in frame order, while the main thread decodes; the frames ``analysis_fps`` picks are matched on a worker
thread, those of still stretches held (sampling.py). Each matched frame is cached (cache.py) as soon as it is
measured."""

from __future__ import annotations

import contextlib
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Protocol

import cv2
import numpy as np

from comfortkit.analysis.cache import AnalysisCache
from comfortkit.analysis.decode_record import DecodeRecord
from comfortkit.analysis.result import PREVIEW_WIDTH_PX
from comfortkit.analysis.sampling import StillFrames, store_held
from comfortkit.analysis.segment_plan import CORES_PER_PASS
from comfortkit.analysis.settings import AnalysisSettings, analysed_frame
from comfortkit.analysis.shots import CUT_DETECTOR_WIDTH_PX, CutDetector
from comfortkit.comfort.frame_stats import FrameStats, frame_stats
from comfortkit.disparity import SearchRange
from comfortkit.io.frames import frame_thumbnail_bgr
from comfortkit.io.source import DecodedFrame, DecodeLog, StereoSource
from comfortkit.io.spherical import latitude_range, latitude_scaled, poles_masked
from comfortkit.matchers.base import Matcher
from comfortkit.qc.frame import FrameQC, frame_qc
from comfortkit.qc.motion import EyeSignals, eye_lumas
from comfortkit.runtime import interrupts
from comfortkit.runtime.threads import mapped_ahead, opencv_threads, usable_cores
from comfortkit.version import package_version

MAX_FRAMES_IN_FLIGHT = 3
"""Decoded frames waiting for the matcher: bounds memory while decoding runs ahead."""
VIEWS_AHEAD = 4
"""Decoded frames the views thread (cut detector, eye signals, sampler) may lag behind the decoder, so decoding,
the views and matching overlap; the views' Python work still shares the interpreter lock with the matcher's
(docs/benchmarks.md, Film speed)."""
OPENCV_THREADS = max(1, usable_cores() - CORES_PER_PASS)
"""OpenCV's threads during the pass: only the cores beyond those its own threads keep busy. On 2 cores every OpenCV
call runs on its calling thread: the views' calls on their small pictures take about half the CPU time that way
(no pool of threads to wake and to spin waiting), and the matcher's one frame at a time keeps up on its thread."""

Measured = dict[int, tuple[FrameStats, FrameQC | None]]
"""Frame index -> its statistics and (with QC on) its QC measures."""
DecodePass = Callable[
    [StereoSource, AnalysisSettings, Matcher, SearchRange, AnalysisCache, Measured, Callable[[int, int], None] | None],
    DecodeRecord,
]
"""What runs the decode pass: ``decode_and_match`` itself, or ``segments.SegmentedDecode`` (same arguments, same
record)."""


class FrameStore(Protocol):
    """Where ``match_frame`` keeps a measured frame: the AnalysisCache, or a segment worker's (segments.py)."""

    def store_frame(
        self, stats: FrameStats, thumbnail_rgb: np.ndarray, disparity_pct: np.ndarray, qc: FrameQC | None = None
    ) -> None: ...


def decode_and_match(
    source: StereoSource,
    settings: AnalysisSettings,
    matcher: Matcher,
    search: SearchRange,
    cache: AnalysisCache,
    measured: Measured,
    on_frame: Callable[[int, int], None] | None,
) -> DecodeRecord:
    """One decode pass: cut detection on every frame, matching of the analysed ones (cached), those of still
    stretches held (sampling.py)."""
    fps = source.info.fps
    cuts = CutDetector(fps, settings.cut_threshold)
    log = DecodeLog()
    pending: deque[Future] = deque()
    times_s: list[float | None] = []
    total = source.info.frame_count
    signals = EyeSignals(source.eye_width_px, source.eye_height_px) if settings.qc else None
    still = still_frames(source, settings)
    held: list[tuple[int, float, int]] = []

    def views(decoded: DecodedFrame) -> tuple[DecodedFrame, bool, int | None]:
        """On the views thread, in frame order: the cut detector's and the eye signals' small views; whether the
        frame is due and which frame's measures it holds."""
        if source.shot_starts is None:  # shots fixed by the input (photos) need no detector
            cuts.feed(decoded.index, cut_view(source, decoded))
        due = analysed_frame(decoded.index, fps, settings.analysis_fps)
        return decoded, due, eye_views(source, decoded, signals, still, due)

    with (
        opencv_threads(OPENCV_THREADS),
        ThreadPoolExecutor(max_workers=1, thread_name_prefix="comfortkit-match") as pool,
        contextlib.closing(mapped_ahead(views, source.frames(log), VIEWS_AHEAD, "comfortkit-views")) as viewed,
    ):
        for decoded, due, matched_for in viewed:
            if due:
                cached = cache.load_frame(decoded.index, settings.qc)
                if cached is not None:
                    measured[decoded.index] = cached
                elif matched_for is not None:
                    held.append((decoded.index, decoded.time_s, matched_for))
                else:
                    with interrupts.deferred():  # the pool's and the Futures' locks are shared with its thread
                        pending.append(
                            pool.submit(
                                match_frame,
                                source,
                                decoded,
                                matcher,
                                search,
                                settings.matching_width_px,
                                cache,
                                settings.qc,
                            )
                        )
            with interrupts.deferred():
                while pending and (len(pending) > MAX_FRAMES_IN_FLIGHT or pending[0].done()):
                    result = pending.popleft().result()
                    measured[result[0].frame] = result
            times_s += [None] * (decoded.index - len(times_s)) + [round(decoded.time_s, 6)]
            if on_frame:
                on_frame(decoded.index + 1, max(total, decoded.index + 1))
            interrupts.check()
        for future in interrupts.as_completed(pending):
            result = future.result()
            measured[result[0].frame] = result
    store_held(held, measured, cache)
    return DecodeRecord(
        frame_count=len(times_s),
        frame_times_s=times_s,
        cut_frames=cuts.cut_frames,
        errors=log.errors,
        missing_frames=[(first, last) for first, last in log.missing_frames],
        comfortkit=package_version(),
        eye_signals=signals.record() if signals else None,
    )


def still_frames(source: StereoSource, settings: AnalysisSettings) -> StillFrames | None:
    """The adaptive sampler of a video analysed with ``sampling = "adaptive"``; None for fixed sampling and for
    photos (every photo is its own shot)."""
    if settings.sampling != "adaptive" or source.shot_starts is not None:
        return None
    return StillFrames(source.eye_width_px, frozenset(settings.cut_frames or ()))


def eye_views(
    source: StereoSource, decoded: DecodedFrame, signals: EyeSignals | None, still: StillFrames | None, due: bool
) -> int | None:
    """Feeds the frame's small eye views to the QC eye signals and the adaptive sampler; returns the frame whose
    measures this due frame holds (None: match it)."""
    if signals is None and still is None:
        return None
    lumas = eye_lumas(source, decoded)
    if signals is not None:
        signals.feed(decoded.index, *lumas, keyframe=decoded.frame.key_frame)
    return None if still is None else still.feed(decoded.index, *lumas, keyframe=decoded.frame.key_frame, due=due)


def cut_view(source: StereoSource, decoded: DecodedFrame) -> np.ndarray:
    """The left eye's stored view, small and BGR, for the cut detector."""
    first = None if decoded.right_frame is not None else (lambda small: source.layout.split(small)[0])
    return frame_thumbnail_bgr(decoded.frame, CUT_DETECTOR_WIDTH_PX * source.layout.columns, first)


def match_frame(
    source: StereoSource,
    decoded: DecodedFrame,
    matcher: Matcher,
    search: SearchRange,
    width: int,
    cache: FrameStore,
    with_qc: bool = False,
) -> tuple[FrameStats, FrameQC | None]:
    left, right = source.views_rgb(decoded, width)
    disparity = matcher.match(left, right, search)
    latitudes = latitude_range(source.field_of_view)
    if latitudes is not None:  # equirectangular: degrees at every latitude, poles out of the statistics
        disparity = latitude_scaled(disparity, latitudes)
    stats = frame_stats(
        decoded.index, decoded.time_s, disparity if latitudes is None else poles_masked(disparity, latitudes), search
    )
    preview_size = (PREVIEW_WIDTH_PX, max(2, int(round(left.shape[0] * PREVIEW_WIDTH_PX / left.shape[1]))))
    pct = np.where(disparity.valid, disparity.px * (100.0 / disparity.width_px), np.nan).astype(np.float32)
    qc_measures = frame_qc(decoded.index, left, right, disparity, source.eye_height_px) if with_qc else None
    cache.store_frame(
        stats,
        cv2.resize(left, preview_size, interpolation=cv2.INTER_AREA),
        cv2.resize(pct, preview_size, interpolation=cv2.INTER_NEAREST),
        qc_measures,
    )
    return stats, qc_measures
