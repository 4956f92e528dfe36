"""``analyze``: decode -> match -> frame statistics -> shots -> comfort scores -> QC verdicts.

The video is streamed once (frame_pass.py); a re-run or ``reposition`` reuses the cached frames (cache.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from comfortkit.analysis.cache import AnalysisCache, default_cache_root, file_identity
from comfortkit.analysis.decode_record import DecodeRecord
from comfortkit.analysis.frame_pass import DecodePass, Measured, decode_and_match
from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.result import Analysis
from comfortkit.analysis.settings import AnalysisSettings, analysed_frame, create_matcher, search_range_pct
from comfortkit.analysis.shots import Shot, shots_from_cuts
from comfortkit.comfort import BudgetLimits, budget_limits
from comfortkit.comfort.scoring import ShotScore, score_shot
from comfortkit.disparity import SearchRange
from comfortkit.display import Display, HeadsetDisplay
from comfortkit.errors import UserError
from comfortkit.io.open import open_stereo
from comfortkit.io.photos import PhotoSource
from comfortkit.io.source import StereoSource
from comfortkit.io.spherical import POLE_MASK_LATITUDE_DEG, latitude_range
from comfortkit.io.timecode import Clock
from comfortkit.qc.judging import judge_shots
from comfortkit.qc.shot import ShotQC
from comfortkit.version import package_version


def analyze(
    input_path: str | Path,
    settings: AnalysisSettings,
    on_frame: Callable[[int, int], None] | None = None,
    source: StereoSource | None = None,
    decode_pass: DecodePass | None = None,
) -> Analysis:
    """Analyse a stereo video (``source``: the input already opened with the settings' layout).

    ``on_frame(done, total)`` is called as frames are decoded. ``decode_pass`` replaces the single
    pass ``decode_and_match`` (same arguments, same record): ``segments.SegmentedDecode``.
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
    matcher = create_matcher(settings)
    cache = AnalysisCache(settings.cache_root or default_cache_root(), cache_key(source, settings, search))
    measured: Measured = {}
    decode = cached_decode(cache, source.info.fps, settings, measured, on_frame)
    if decode is None:
        decode = (decode_pass or decode_and_match)(source, settings, matcher, search, cache, measured, on_frame)
        cache.store_decode(decode)
    frame_count = decode.frame_count
    if frame_count == 0:
        raise UserError(f"No frame of '{source.info.path}' could be decoded.")
    cut_frames, warnings = _cuts(settings, source, decode)
    shots = shots_from_cuts(cut_frames, frame_count)
    ordered = [measured[i] for i in sorted(measured)]
    clock = Clock.of_file(source.info.fps, source.info.timecode)
    frames = FrameTable.build(
        [stats for stats, _ in ordered],
        [qc for _, qc in ordered if qc is not None] if settings.qc else None,  # with QC on, every frame has its QC
        shots,
        display,
        clock,
    )
    scores = score_shots(shots, frames, limits, display, source.info.fps, settings.max_jump_pct)
    qc_shots: list[ShotQC] = []
    if settings.qc:
        qc_shots, scores = judge_shots(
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


def cache_key(source: StereoSource, settings: AnalysisSettings, search: SearchRange) -> dict:
    """Every input and setting that changes a frame's measures: the cache's key."""
    key: dict[str, Any] = {
        "comfortkit": package_version(),  # a new release may match differently
        "input": file_identity(source.info.path),
        "right": file_identity(source.right_info.path) if source.right_info else None,
        "layout": source.layout.name,
        "swap_eyes": source.swap_eyes,
        "matcher": settings.matcher,
        "weights": file_identity(Path(settings.matcher_weights)) if settings.matcher_weights else None,
        "width_px": settings.matching_width_px,
        "search_px": [search.min_px, search.max_px],
        "analysis_fps": settings.analysis_fps,
        "sampling": settings.sampling,
        "cut_threshold": settings.cut_threshold,
        "qc": settings.qc,
    }
    if isinstance(source, PhotoSource):  # a folder's own identity misses a photo edited in place
        key["photos"] = [file_identity(path) for path in source.files]
    if latitude_range(source.field_of_view) is not None:
        key["latitude_handling"] = f"cos-scaled, poles beyond {POLE_MASK_LATITUDE_DEG:g} deg masked"
    return key


def cached_decode(
    cache: AnalysisCache,
    fps: float,
    settings: AnalysisSettings,
    measured: Measured,
    on_frame: Callable[[int, int], None] | None,
) -> DecodeRecord | None:
    """The cached decode record, every analysed frame's measures put in ``measured``; None (decode again) when the
    record or any frame's entry is missing."""
    decode = cache.load_decode()
    if decode is None:
        return None
    for index in range(decode.frame_count):
        if analysed_frame(index, fps, settings.analysis_fps):
            cached = cache.load_frame(index, settings.qc)
            if cached is None:
                return None  # an entry went missing: decode again
            measured[index] = cached
    if on_frame:
        on_frame(decode.frame_count, decode.frame_count)
    return decode


def _cuts(settings: AnalysisSettings, source: StereoSource, decode: DecodeRecord) -> tuple[list[int], list[str]]:
    """The cut frames (the cut list's, else the input's own, else detected) and the decode pass' warnings, with one
    for cuts of the cut list past the last frame."""
    if settings.cut_frames is not None:
        cut_frames = list(settings.cut_frames)
    elif source.shot_starts is not None:
        cut_frames = list(source.shot_starts)
    else:
        cut_frames = decode.cut_frames
    beyond = [c for c in cut_frames if c >= decode.frame_count]
    warnings = list(decode.warnings)
    if beyond:
        warnings.append(
            f"the cut list's cuts at frames {', '.join(map(str, beyond))} lie beyond the last frame "
            f"({decode.frame_count - 1}) and were ignored"
        )
    return cut_frames, warnings


def score_shots(
    shots: list[Shot], frames: FrameTable, limits: BudgetLimits, display: Display, fps: float, max_jump_pct: float
) -> list[ShotScore]:
    """Each shot scored from its analysed frames, the shot before's frames judging the depth jump at its cut."""
    of = [frames.rows(shot.start_frame, shot.end_frame) for shot in shots]
    return [
        score_shot(shot, rows, previous, limits, display, fps, max_jump_pct)
        for shot, rows, previous in zip(shots, of, [None, *of[:-1]], strict=True)
    ]
