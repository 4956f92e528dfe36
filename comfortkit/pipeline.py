"""The analysis pipeline: decode -> match -> frame stats -> shots -> comfort scores.

``analyze`` streams the video once: every frame feeds the cut detector (shrunk), the frames
picked by ``analysis_fps`` are matched on a worker thread while decoding goes on. Results are
cached per frame (cache.py), so a re-run or ``reposition`` reuses them.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections import deque
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Callable

import cv2
import numpy as np

from comfortkit import __version__
from comfortkit.cache import AnalysisCache, default_cache_root, file_identity
from comfortkit.comfort import BudgetLimits, budget_limits
from comfortkit.comfort.frame_stats import FrameStats, frame_stats
from comfortkit.comfort.scoring import DEFAULT_MAX_JUMP_PCT, ShotScore, score_shot
from comfortkit.disparity import SearchRange
from comfortkit.errors import UserError
from comfortkit.geometry import DISPLAY_PRESETS, Display
from comfortkit.io.video import DecodedFrame, DecodeLog, StereoSource, frame_thumbnail_bgr, open_stereo
from comfortkit.matchers import DEFAULT_MATCHER, DEFAULT_MATCHING_WIDTH_PX, accepts, create, names
from comfortkit.shots import CUT_DETECTOR_WIDTH_PX, CutDetector, Shot, read_cut_list, shots_from_cuts

PREVIEW_WIDTH_PX = 240
"""Width of the thumbnail and coarse disparity map kept per analysed frame for the report."""
MAX_FRAMES_IN_FLIGHT = 3
"""Decoded frames waiting for the matcher: bounds memory while decoding runs ahead."""


@dataclass(frozen=True)
class AnalysisSettings:
    """Everything ``analyze`` needs besides the input file."""

    display: Display = field(default_factory=lambda: DISPLAY_PRESETS["tv-65"])
    budget: str = "sky"
    matcher: str = DEFAULT_MATCHER
    matcher_weights: Path | None = None
    layout: str = "auto"
    right: Path | None = None
    swap_eyes: bool = False
    analysis_fps: float = 2.0
    matching_width_px: int = DEFAULT_MATCHING_WIDTH_PX
    cuts_file: Path | None = None
    cut_threshold: float = 27.0
    max_jump_pct: float = DEFAULT_MAX_JUMP_PCT
    cache_root: Path | None = None

    def __post_init__(self) -> None:
        if not (self.analysis_fps > 0 and math.isfinite(self.analysis_fps)):
            raise UserError(f"--analysis-fps must be a positive number of frames per second, not {self.analysis_fps}.")
        if not 64 <= self.matching_width_px <= 7680:
            raise UserError(f"--width must be between 64 and 7680 px, not {self.matching_width_px}.")


@dataclass(frozen=True)
class FrameTable:
    """Analysed frames as columns (numpy arrays), with the shot each belongs to."""

    frame: np.ndarray
    time_s: np.ndarray
    shot: np.ndarray
    disp_p1_pct: np.ndarray
    disp_p5_pct: np.ndarray
    disp_p50_pct: np.ndarray
    disp_p95_pct: np.ndarray
    disp_p99_pct: np.ndarray
    behind_share: np.ndarray
    valid_share: np.ndarray
    window_left_share: np.ndarray
    window_right_share: np.ndarray
    range_edge_share: np.ndarray

    @classmethod
    def build(cls, stats: list[FrameStats], shots: list[Shot]) -> "FrameTable":
        frame = np.array([s.frame for s in stats], dtype=np.int64)
        starts = np.array([s.start_frame for s in shots], dtype=np.int64)
        shot = np.searchsorted(starts, frame, side="right").astype(np.int64)
        columns = {f.name: np.array([getattr(s, f.name) for s in stats], dtype=np.float64)
                   for f in fields(cls) if f.name not in ("frame", "shot")}
        return cls(frame=frame, shot=shot, **columns)

    def column_names(self) -> list[str]:
        return [f.name for f in fields(self)]


@dataclass(frozen=True)
class Analysis:
    """What ``analyze`` found: the source, the display and budget, frames, shots and their scores."""

    source: StereoSource
    settings: AnalysisSettings
    limits: BudgetLimits
    search_range_px: SearchRange
    frame_count: int
    frames: FrameTable
    frame_stats: list[FrameStats]
    shots: list[ShotScore]
    decode_errors: list[str]
    missing_frames: list[tuple[int, int]]
    cache: AnalysisCache

    @property
    def display(self) -> Display:
        return self.settings.display


def search_range_pct(limits: BudgetLimits, display: Display) -> tuple[float, float]:
    """Signed hypotheses (%W) from the budget: 3x the front limit in front, and behind the wider of
    twice the behind limit and 1.5x divergence, so content well outside the budget is still measured.

    At least 8 %W each way, at most 25 %W.
    """
    front = 3.0 * limits.front_max_pct if math.isfinite(limits.front_max_pct) else 8.0
    behind_limit = limits.behind_max_pct if math.isfinite(limits.behind_max_pct) else display.divergence_pct
    behind = max(2.0 * behind_limit, 1.5 * display.divergence_pct)
    clamp = lambda v: min(25.0, max(8.0, v))  # noqa: E731
    return -clamp(behind), clamp(front)


def _create_matcher(settings: AnalysisSettings):
    if settings.matcher_weights is None:
        return create(settings.matcher)
    if settings.matcher in names() and not accepts(settings.matcher, "weights"):
        raise UserError(f"Matcher '{settings.matcher}' takes no weights; --weights is for the neural matchers (raft, raft-reposition).")
    if not Path(settings.matcher_weights).is_file():
        raise UserError(f"Weights file '{settings.matcher_weights}' does not exist.")
    return create(settings.matcher, weights=str(settings.matcher_weights))


def analysed_frame(index: int, video_fps: float, analysis_fps: float) -> bool:
    """Whether frame ``index`` is matched: the first frame of each 1/analysis_fps interval."""
    if analysis_fps >= video_fps:
        return True
    return index == 0 or int(index * analysis_fps / video_fps) != int((index - 1) * analysis_fps / video_fps)


def analyze(input_path: str | Path, settings: AnalysisSettings, on_frame: Callable[[int, int], None] | None = None) -> Analysis:
    """Analyse a stereo video. ``on_frame(done, total)`` is called as frames are decoded."""
    source = open_stereo(input_path, settings.layout, settings.right, settings.swap_eyes)
    display = settings.display
    limits = budget_limits(settings.budget, display)
    lo_pct, hi_pct = search_range_pct(limits, display)
    width = settings.matching_width_px
    search = SearchRange(lo_pct * width / 100.0, hi_pct * width / 100.0)
    matcher = _create_matcher(settings)
    key = {
        "comfortkit": __version__,  # a new release may match differently
        "input": file_identity(source.info.path),
        "right": file_identity(source.right_info.path) if source.right_info else None,
        "layout": source.layout.name, "swap_eyes": source.swap_eyes, "matcher": settings.matcher,
        "weights": file_identity(Path(settings.matcher_weights)) if settings.matcher_weights else None,
        "width_px": width, "search_px": [search.min_px, search.max_px], "analysis_fps": settings.analysis_fps,
        "cut_threshold": settings.cut_threshold,
    }
    cache = AnalysisCache(settings.cache_root or default_cache_root(), key)
    decode = cache.load_decode()
    fps = source.info.fps
    stats: dict[int, FrameStats] = {}
    if decode is not None:
        for index in range(decode["frame_count"]):
            if analysed_frame(index, fps, settings.analysis_fps):
                cached = cache.load_frame(index)
                if cached is None:
                    decode = None  # an entry went missing: decode again
                    break
                stats[index] = cached
        if on_frame and decode is not None:
            on_frame(decode["frame_count"], decode["frame_count"])
    if decode is None:
        decode = _decode_and_match(source, settings, matcher, search, cache, stats, on_frame)
        cache.store_decode(decode)
    cut_frames = read_cut_list(settings.cuts_file) if settings.cuts_file else decode["cut_frames"]
    frame_count = decode["frame_count"]
    if frame_count == 0:
        raise UserError(f"No frame of '{source.info.path}' could be decoded.")
    shots = shots_from_cuts(cut_frames, frame_count)
    ordered = [stats[i] for i in sorted(stats)]
    scores = _score_shots(shots, ordered, limits, display, fps, settings.max_jump_pct)
    return Analysis(source, settings, limits, search, frame_count, FrameTable.build(ordered, shots), ordered, scores,
                    decode["errors"], [tuple(r) for r in decode["missing_frames"]], cache)


def _decode_and_match(source: StereoSource, settings: AnalysisSettings, matcher, search: SearchRange,
                      cache: AnalysisCache, stats: dict[int, FrameStats], on_frame) -> dict:
    """One decode pass: cut detection on every frame, matching of the analysed ones (cached)."""
    fps = source.info.fps
    cuts = CutDetector(fps, settings.cut_threshold)
    log = DecodeLog()
    pending: deque[Future] = deque()
    last_index = -1
    total = source.info.frame_count
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="comfortkit-match") as pool:
        for decoded in source.frames(log):
            cuts.feed(decoded.index, _cut_view(source, decoded))
            if analysed_frame(decoded.index, fps, settings.analysis_fps):
                cached = cache.load_frame(decoded.index)
                if cached is not None:
                    stats[decoded.index] = cached
                else:
                    pending.append(pool.submit(_match_frame, source, decoded, matcher, search, settings.matching_width_px, cache))
            while pending and (len(pending) > MAX_FRAMES_IN_FLIGHT or pending[0].done()):
                result = pending.popleft().result()
                stats[result.frame] = result
            last_index = decoded.index
            if on_frame:
                on_frame(decoded.index + 1, max(total, decoded.index + 1))
        for future in pending:
            result = future.result()
            stats[result.frame] = result
    return {"frame_count": last_index + 1, "cut_frames": cuts.cut_frames, "errors": log.errors,
            "missing_frames": log.missing_frames, "comfortkit": __version__}


def _cut_view(source: StereoSource, decoded: DecodedFrame) -> np.ndarray:
    """The left eye's stored view, small and BGR, for the cut detector."""
    small = frame_thumbnail_bgr(decoded.frame, CUT_DETECTOR_WIDTH_PX * source.layout.columns)
    return small if decoded.right_frame is not None else source.layout.split(small)[0]


def _match_frame(source: StereoSource, decoded: DecodedFrame, matcher, search: SearchRange, width: int,
                 cache: AnalysisCache) -> FrameStats:
    left, right = source.views_rgb(decoded, width)
    disparity = matcher.match(left, right, search)
    stats = frame_stats(decoded.index, decoded.time_s, disparity, search)
    preview_size = (PREVIEW_WIDTH_PX, max(2, int(round(left.shape[0] * PREVIEW_WIDTH_PX / left.shape[1]))))
    pct = np.where(disparity.valid, disparity.px * (100.0 / disparity.width_px), np.nan).astype(np.float32)
    cache.store_frame(stats, cv2.resize(left, preview_size, interpolation=cv2.INTER_AREA),
                      cv2.resize(pct, preview_size, interpolation=cv2.INTER_NEAREST))
    return stats


def _score_shots(shots: list[Shot], stats: list[FrameStats], limits: BudgetLimits, display: Display, fps: float,
                 max_jump_pct: float) -> list[ShotScore]:
    frames = [s.frame for s in stats]  # sorted
    frames_of = {shot.shot: stats[bisect_left(frames, shot.start_frame) : bisect_right(frames, shot.end_frame)] for shot in shots}
    scores = []
    for shot in shots:
        previous = frames_of.get(shot.shot - 1, [])
        scores.append(score_shot(shot, frames_of[shot.shot], previous, limits, display, fps, max_jump_pct))
    return scores
