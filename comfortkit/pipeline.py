"""The analysis pipeline: decode -> match -> frame stats -> shots -> comfort scores.

``analyze`` streams the video once: every frame feeds the cut detector (shrunk), the frames
picked by ``analysis_fps`` are matched on a worker thread while decoding goes on. Results are
cached per frame (cache.py), so a re-run or ``reposition`` reuses them.
"""

from __future__ import annotations

import json
import math
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import cv2
import numpy as np

from comfortkit import __version__, constants, interrupts
from comfortkit.cache import AnalysisCache, default_cache_root, file_identity
from comfortkit.comfort import BudgetLimits, budget_limits, create_rule
from comfortkit.comfort.frame_stats import FrameStats, frame_stats
from comfortkit.comfort.scoring import ShotScore, score_shot
from comfortkit.decode_record import DecodeRecord
from comfortkit.disparity import SearchRange
from comfortkit.errors import UserError
from comfortkit.frame_table import FrameTable
from comfortkit.geometry import DISPLAY_PRESETS, Display, HeadsetDisplay
from comfortkit.io.photos import PhotoSource
from comfortkit.io.spherical import POLE_MASK_LATITUDE_DEG, latitude_scaled, poles_masked
from comfortkit.io.video import DecodedFrame, DecodeLog, StereoSource, frame_thumbnail_bgr, open_stereo
from comfortkit.matchers import DEFAULT_MATCHER, accepts, check, create, names
from comfortkit.qc import pipeline as qc
from comfortkit.qc.frame import FrameQC
from comfortkit.qc.limits import QCLimits
from comfortkit.qc.shot import ShotQC
from comfortkit.registry import spelled_out
from comfortkit.sampling import SAMPLING_MODES, StillFrames, store_held
from comfortkit.shots import CUT_DETECTOR_WIDTH_PX, CutDetector, Shot, shots_from_cuts
from comfortkit.timecode import Clock

PREVIEW_WIDTH_PX = 240
"""Width of the thumbnail and coarse disparity map kept per analysed frame for the report."""
MAX_FRAMES_IN_FLIGHT = 3
"""Decoded frames waiting for the matcher: bounds memory while decoding runs ahead."""


@dataclass(frozen=True)
class AnalysisSettings:
    """Everything ``analyze`` needs besides the input file."""

    display: Display = field(default_factory=lambda: DISPLAY_PRESETS[constants.DISPLAY])
    budget: str = constants.BUDGET
    matcher: str = DEFAULT_MATCHER
    matcher_weights: Path | None = None
    layout: str = constants.LAYOUT
    right: Path | None = None
    swap_eyes: bool = False
    analysis_fps: float = constants.ANALYSIS_FPS
    sampling: str = constants.SAMPLING
    """``adaptive``: a due frame in a still stretch holds the last matched frame's measures (sampling.py);
    ``fixed``: every frame ``analysis_fps`` picks is matched."""
    matching_width_px: int = constants.MATCHING_WIDTH_PX
    cut_frames: tuple[int, ...] | None = None
    """Cuts from a cut list (``shots.read_cut_list``, read before any decoding), else detected."""
    cut_threshold: float = constants.CUT_THRESHOLD
    max_jump_pct: float = constants.MAX_JUMP_PCT
    cache_root: Path | None = None
    qc: bool = True
    qc_limits: QCLimits = field(default_factory=QCLimits)

    def __post_init__(self) -> None:
        """Every setting is checked here, before a file is opened or a frame decoded."""
        if not (self.analysis_fps > 0 and math.isfinite(self.analysis_fps)):
            raise UserError(f"--analysis-fps must be a positive number of frames per second, not {self.analysis_fps}.")
        if self.sampling not in SAMPLING_MODES:
            raise UserError(f"--sampling must be {' or '.join(SAMPLING_MODES)}, not '{self.sampling}'.")
        if not 64 <= self.matching_width_px <= 7680:
            raise UserError(f"--width must be between 64 and 7680 px, not {self.matching_width_px}.")
        if not (math.isfinite(self.cut_threshold) and self.cut_threshold > 0):
            raise UserError(
                "--cut-threshold must be a positive number (PySceneDetect's scale, default 27), "
                f"not {self.cut_threshold}."
            )
        if not (math.isfinite(self.max_jump_pct) and self.max_jump_pct >= 0):
            raise UserError(f"--max-jump-pct must be a number of %W >= 0, not {self.max_jump_pct}.")
        create_rule(
            self.budget
        )  # an unknown budget is a UserError (a headset's limits wait for the content's field of view)
        check(self.matcher)

    def record(self) -> dict:
        """JSON-ready: every setting that shapes the results (not the cache folder; the cut list's frames aside,
        which summary.json's shots show), as summary.json keeps it so a catalogue rerun can tell a title analysed
        otherwise."""
        chosen = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("cache_root", "cut_frames")}
        chosen["display"] = {"kind": type(self.display).__name__} | asdict(self.display)
        chosen["qc_limits"] = asdict(self.qc_limits)
        return json.loads(json.dumps(chosen, default=str))


@dataclass(frozen=True)
class Analysis:
    """What ``analyze`` found: the source, the display and budget, frames, shots and their scores."""

    source: StereoSource
    settings: AnalysisSettings
    limits: BudgetLimits
    search_range_px: SearchRange
    frame_count: int
    frame_times_s: np.ndarray
    """Presentation time (s) of every frame index, NaN where a frame was lost."""
    frames: FrameTable
    """The analysed frames: every statistic of comfortkit/statistics.py (QC's only with QC on) and the histograms."""
    shots: list[ShotScore]
    decode_errors: list[str]
    missing_frames: list[tuple[int, int]]
    cache: AnalysisCache
    warnings: list[str] = field(default_factory=list)
    """The decode pass's (e.g. segments that fell back to one pass) and problems with the settings found once the
    video was read (e.g. cuts beyond its last frame)."""
    qc_shots: list[ShotQC] = field(default_factory=list)
    settings_record: dict = field(default_factory=dict)
    """``AnalysisSettings.record()`` of the settings as given (before a headset's display met the content)."""

    @property
    def display(self) -> Display:
        return self.settings.display

    @property
    def clock(self) -> Clock:
        """Frame index ↔ timecode at the file's rate, from its start timecode when it has one."""
        return Clock.of_file(self.source.info.fps, self.source.info.timecode)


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
    if not accepts(settings.matcher, "weights"):
        neural = spelled_out([name for name in names() if accepts(name, "weights")], "and")
        raise UserError(
            f"Matcher '{settings.matcher}' takes no weights; --weights is for the neural matchers ({neural})."
        )
    if not Path(settings.matcher_weights).is_file():
        raise UserError(f"Weights file '{settings.matcher_weights}' does not exist.")
    return create(settings.matcher, weights=str(settings.matcher_weights))


def analysed_frame(index: int, video_fps: float, analysis_fps: float) -> bool:
    """Whether frame ``index`` is matched: the first frame of each 1/analysis_fps interval."""
    if analysis_fps >= video_fps:
        return True
    return index == 0 or int(index * analysis_fps / video_fps) != int((index - 1) * analysis_fps / video_fps)


def analyze(
    input_path: str | Path,
    settings: AnalysisSettings,
    on_frame: Callable[[int, int], None] | None = None,
    source: StereoSource | None = None,
    decode_pass: Callable[..., DecodeRecord] | None = None,
) -> Analysis:
    """Analyse a stereo video (``source``: the input already opened with the settings' layout).

    ``on_frame(done, total)`` is called as frames are decoded. ``decode_pass`` replaces the single
    pass ``_decode_and_match`` (same arguments, same record): ``segments.SegmentedDecode``.
    """
    source = source or open_stereo(input_path, settings.layout, settings.right, settings.swap_eyes)
    settings_record = settings.record()
    if isinstance(settings.display, HeadsetDisplay):
        settings = replace(settings, display=settings.display.for_content(source.field_of_view, source.info.path.name))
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
        "layout": source.layout.name,
        "swap_eyes": source.swap_eyes,
        "matcher": settings.matcher,
        "weights": file_identity(Path(settings.matcher_weights)) if settings.matcher_weights else None,
        "width_px": width,
        "search_px": [search.min_px, search.max_px],
        "analysis_fps": settings.analysis_fps,
        "sampling": settings.sampling,
        "cut_threshold": settings.cut_threshold,
        "qc": settings.qc,
    }
    if isinstance(source, PhotoSource):  # a folder's own identity misses a photo edited in place
        key["photos"] = [file_identity(path) for path in source.files]
    if _latitude_range(source) is not None:
        key["latitude_handling"] = f"cos-scaled, poles beyond {POLE_MASK_LATITUDE_DEG:g} deg masked"
    cache = AnalysisCache(settings.cache_root or default_cache_root(), key)
    decode = cache.load_decode()
    fps = source.info.fps
    measured: dict[int, tuple[FrameStats, FrameQC | None]] = {}
    if decode is not None:
        for index in range(decode.frame_count):
            if analysed_frame(index, fps, settings.analysis_fps):
                cached = cache.load_frame(index, settings.qc)
                if cached is None:
                    decode = None  # an entry went missing: decode again
                    break
                measured[index] = cached
        if on_frame and decode is not None:
            on_frame(decode.frame_count, decode.frame_count)
    if decode is None:
        decode = (decode_pass or _decode_and_match)(source, settings, matcher, search, cache, measured, on_frame)
        cache.store_decode(decode)
    cut_frames = (
        list(settings.cut_frames)
        if settings.cut_frames is not None
        else list(source.shot_starts)
        if source.shot_starts is not None
        else decode.cut_frames
    )
    frame_count = decode.frame_count
    if frame_count == 0:
        raise UserError(f"No frame of '{source.info.path}' could be decoded.")
    beyond = [c for c in cut_frames if c >= frame_count]
    warnings = list(decode.warnings) + (
        [
            f"the cut list's cuts at frames {', '.join(map(str, beyond))} lie beyond the last frame "
            f"({frame_count - 1}) and were ignored"
        ]
        if beyond
        else []
    )
    shots = shots_from_cuts(cut_frames, frame_count)
    ordered = [measured[i] for i in sorted(measured)]
    clock = Clock.of_file(fps, source.info.timecode)
    frames = FrameTable.build(
        [stats for stats, _ in ordered], [qc for _, qc in ordered] if settings.qc else None, shots, display, clock
    )
    scores = _score_shots(shots, frames, limits, display, fps, settings.max_jump_pct)
    qc_shots = []
    if settings.qc:
        qc_shots, scores = qc.judge_shots(
            shots, scores, frames, decode.eye_signals, settings.qc_limits, source.eye_height_px
        )
    times = np.array([math.nan if t is None else t for t in decode.frame_times_s], dtype=np.float64)
    return Analysis(
        source=source,
        settings=settings,
        limits=limits,
        search_range_px=search,
        frame_count=frame_count,
        frame_times_s=times,
        frames=frames,
        shots=scores,
        decode_errors=decode.errors,
        missing_frames=decode.missing_frames,
        cache=cache,
        warnings=warnings,
        qc_shots=qc_shots,
        settings_record=settings_record,
    )


def _decode_and_match(
    source: StereoSource,
    settings: AnalysisSettings,
    matcher,
    search: SearchRange,
    cache: AnalysisCache,
    measured: dict[int, tuple[FrameStats, FrameQC | None]],
    on_frame,
) -> DecodeRecord:
    """One decode pass: cut detection on every frame, matching of the analysed ones (cached), those of still
    stretches held (sampling.py)."""
    fps = source.info.fps
    cuts = CutDetector(fps, settings.cut_threshold)
    log = DecodeLog()
    pending: deque[Future] = deque()
    times_s: list[float | None] = []
    total = source.info.frame_count
    signals = qc.EyeSignals(source.eye_width_px, source.eye_height_px) if settings.qc else None
    still = still_frames(source, settings)
    held: list[tuple[int, float, int]] = []
    with ThreadPoolExecutor(max_workers=1, thread_name_prefix="comfortkit-match") as pool:
        for decoded in source.frames(log):
            if source.shot_starts is None:  # shots fixed by the input (photos) need no detector
                cuts.feed(decoded.index, _cut_view(source, decoded))
            due = analysed_frame(decoded.index, fps, settings.analysis_fps)
            matched_for = _eye_views(source, decoded, signals, still, due)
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
                                _match_frame,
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
        missing_frames=[tuple(run) for run in log.missing_frames],
        comfortkit=__version__,
        eye_signals=signals.record() if signals else None,
    )


def still_frames(source: StereoSource, settings: AnalysisSettings) -> StillFrames | None:
    """The adaptive sampler of a video analysed with ``sampling = "adaptive"``; None for fixed sampling and for
    photos (every photo is its own shot)."""
    if settings.sampling != "adaptive" or source.shot_starts is not None:
        return None
    return StillFrames(source.eye_width_px, frozenset(settings.cut_frames or ()))


def _eye_views(
    source: StereoSource, decoded: DecodedFrame, signals: qc.EyeSignals | None, still: StillFrames | None, due: bool
) -> int | None:
    """Feeds the frame's small eye views to the QC eye signals and the adaptive sampler; returns the frame whose
    measures this due frame holds (None: match it)."""
    if signals is None and still is None:
        return None
    lumas = qc.eye_lumas(source, decoded)
    if signals is not None:
        signals.feed(decoded.index, *lumas)
    return None if still is None else still.feed(decoded.index, *lumas, keyframe=decoded.frame.key_frame, due=due)


def _cut_view(source: StereoSource, decoded: DecodedFrame) -> np.ndarray:
    """The left eye's stored view, small and BGR, for the cut detector."""
    small = frame_thumbnail_bgr(decoded.frame, CUT_DETECTOR_WIDTH_PX * source.layout.columns)
    return small if decoded.right_frame is not None else source.layout.split(small)[0]


def _match_frame(
    source: StereoSource,
    decoded: DecodedFrame,
    matcher,
    search: SearchRange,
    width: int,
    cache: AnalysisCache,
    with_qc: bool = False,
) -> tuple[FrameStats, FrameQC | None]:
    left, right = source.views_rgb(decoded, width)
    disparity = matcher.match(left, right, search)
    latitudes = _latitude_range(source)
    if latitudes is not None:  # equirectangular: degrees at every latitude, poles out of the statistics
        disparity = latitude_scaled(disparity, latitudes)
    stats = frame_stats(
        decoded.index, decoded.time_s, disparity if latitudes is None else poles_masked(disparity, latitudes), search
    )
    preview_size = (PREVIEW_WIDTH_PX, max(2, int(round(left.shape[0] * PREVIEW_WIDTH_PX / left.shape[1]))))
    pct = np.where(disparity.valid, disparity.px * (100.0 / disparity.width_px), np.nan).astype(np.float32)
    frame_qc = qc.frame_qc(decoded.index, left, right, disparity, source.eye_height_px) if with_qc else None
    cache.store_frame(
        stats,
        cv2.resize(left, preview_size, interpolation=cv2.INTER_AREA),
        cv2.resize(pct, preview_size, interpolation=cv2.INTER_NEAREST),
        frame_qc,
    )
    return stats, frame_qc


def _latitude_range(source: StereoSource) -> tuple[float, float] | None:
    """(top, bottom) latitude (deg) of equirectangular views, None for flat ones."""
    fov = source.field_of_view
    return fov.latitude_range_deg if fov is not None and fov.projection == "equirectangular" else None


def _score_shots(
    shots: list[Shot], frames: FrameTable, limits: BudgetLimits, display: Display, fps: float, max_jump_pct: float
) -> list[ShotScore]:
    """Each shot scored from its analysed frames, the shot before's frames judging the depth jump at its cut."""
    of = [frames.rows(shot.start_frame, shot.end_frame) for shot in shots]
    return [
        score_shot(shot, rows, previous, limits, display, fps, max_jump_pct)
        for shot, rows, previous in zip(shots, of, [None, *of[:-1]], strict=True)
    ]
