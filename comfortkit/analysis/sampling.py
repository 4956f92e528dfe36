"""Adaptive temporal sampling: in a still stretch, a frame due for matching holds the last matched frame's measures.

``analysis_fps`` picks the frames due for matching (settings.analysed_frame). With ``sampling = "adaptive"``
(the default) a due frame is *held* instead of matched when, against the last frame matched since the latest
keyframe, on the small blurred luma views every frame already has (qc/motion.eye_lumas):

- the horizontal offset between the eyes (column-profile cross-correlation, px at the unsqueezed eye width N)
  moved by at most OFFSET_TOLERANCE_PCT: a convergence pull or a drifting ZDP shift always moves it;
- each eye changed by at most CHANGE_FACTOR times its change from the frame before plus CHANGE_FLOOR levels
  (grain changes every frame; motion piles up against the reference);
- at most MAX_HELD due frames in a row are held (at 2 fps: a match every 2 s or sooner).

A held frame's depth statistics are the matched frame's, with its own frame number and time and
``measured_frame`` naming the frame measured (frames.csv); its QC measures likewise, without the eye-order votes,
which are not counted twice. Decisions restart at every keyframe, where segments (segments.py) start, so a
segmented analysis holds the same frames as one pass, and at every cut given in advance (``--cuts``): a held
frame never holds a frame of another shot there, even between two shots of one still view. ``sampling = "fixed"``
matches every due frame.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from comfortkit.analysis.cache import AnalysisCache
from comfortkit.comfort.frame_stats import FrameStats
from comfortkit.qc.frame import FrameQC
from comfortkit.qc.motion import mean_difference, mean_profile, profile_shift

SAMPLING_MODES = ("adaptive", "fixed")
OFFSET_TOLERANCE_PCT = 0.05
"""Largest move of the eyes' horizontal offset (%W) over which a due frame is still held: the analysis' accuracy
bound (median p1/p99 error <= 0.05 %W on the ground-truth clips)."""
CHANGE_FACTOR, CHANGE_FLOOR = 2.0, 0.5
"""A held frame differs from the reference by at most CHANGE_FACTOR x its change from the frame before
+ CHANGE_FLOOR 8-bit levels (mean |difference| of the blurred views), in each eye."""
MAX_HELD = 3
"""Due frames held in a row at most, before one is matched again."""


class StillFrames:
    """Fed every decoded frame's eye views in order; says which due frames can hold a matched frame's measures."""

    def __init__(self, eye_width_px: int, restarts: frozenset[int] = frozenset()):
        """``restarts``: frames (beside keyframes) where decisions start afresh: the given cuts."""
        self.eye_width_px = eye_width_px
        self.restarts = restarts
        self._reference: tuple[int, np.ndarray, np.ndarray, float] | None = None
        self._previous: tuple[int, np.ndarray, np.ndarray] | None = None
        self._held = 0

    def feed(self, index: int, left: np.ndarray, right: np.ndarray, keyframe: bool, due: bool) -> int | None:
        """The frame whose measures due frame ``index`` holds, or None when it must be matched (also when not
        ``due``); ``left``/``right``: its blurred 8-bit luma views as stored (qc.motion.eye_lumas)."""
        if keyframe or index in self.restarts:
            self._reference, self._held = None, 0
        previous, self._previous = self._previous, (index, left, right)
        if not due:
            return None
        offset_px = (
            profile_shift(mean_profile(left, axis=0), mean_profile(right, axis=0)) * self.eye_width_px / left.shape[1]
        )
        held = self._holds(index, left, right, offset_px, previous)
        if held is None:
            self._reference, self._held = (index, left, right, offset_px), 0
        else:
            self._held += 1
        return held

    def _holds(
        self,
        index: int,
        left: np.ndarray,
        right: np.ndarray,
        offset_px: float,
        previous: tuple[int, np.ndarray, np.ndarray] | None,
    ) -> int | None:
        reference = self._reference
        if reference is None or self._held >= MAX_HELD or previous is None or previous[0] != index - 1:
            return None
        first, ref_left, ref_right, ref_offset_px = reference
        if abs(offset_px - ref_offset_px) > OFFSET_TOLERANCE_PCT / 100 * self.eye_width_px:
            return None
        for now, before, ref in ((left, previous[1], ref_left), (right, previous[2], ref_right)):
            if mean_difference(now, ref) > CHANGE_FACTOR * mean_difference(now, before) + CHANGE_FLOOR:
                return None
        return first


def held_entry(
    index: int, time_s: float, measured: tuple[FrameStats, FrameQC | None]
) -> tuple[FrameStats, FrameQC | None]:
    """Frame ``index``'s entry holding ``measured``'s measures (measured_frame = the frame matched)."""
    stats, qc = measured
    held_stats = replace(stats, frame=index, time_s=time_s, measured_frame=stats.frame)
    held_qc = None if qc is None else replace(qc, frame=index, order_votes_in=0, order_votes_swapped=0)
    return held_stats, held_qc


def store_held(
    held: list[tuple[int, float, int]], measured: dict[int, tuple[FrameStats, FrameQC | None]], cache: AnalysisCache
) -> None:
    """Each (frame, time (s), frame matched) of ``held`` into ``measured`` and the cache (the matched frame's
    thumbnail and disparity preview with it, read once for the frames held in a row from it)."""
    previews: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for index, time_s, source in held:
        if source not in previews:
            preview = cache.load_preview(source)
            assert preview is not None  # the frame held was matched (and cached) before its holders are stored
            previews = {source: preview}
        entry = held_entry(index, time_s, measured[source])
        cache.store_frame(entry[0], *previews[source], entry[1])
        measured[index] = entry
