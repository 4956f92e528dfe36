"""Cues moved with a re-render's ZDP shift, so they keep their place relative to the picture: per frame
d_new = s (d_old - Δ) with s = N / (N - crop) (docs/science.md §6), d_old the depth the file gives (0, the screen
plane, where it gives none: TTML's and ST 428-7's initial value)."""

from __future__ import annotations

import math

import numpy as np

from comfortkit.subtitling.cues import SubtitleFile
from comfortkit.subtitling.placement import PlacedCue


def shifted_cues(
    subtitles: SubtitleFile, shift_px: np.ndarray, crop_px: np.ndarray, eye_width_px: int, fps: float
) -> list[PlacedCue]:
    """Every cue with its depth per frame after the shift ``shift_px`` and crop ``crop_px`` (per film frame, px at
    ``eye_width_px``)."""
    placed = []
    frame_count = len(shift_px)
    for cue in subtitles.cues:
        frames = cue.frames(fps, frame_count)
        before = 0.0 if cue.disparity_pct is None else cue.disparity_pct
        scale = eye_width_px / (eye_width_px - crop_px[frames])
        after = scale * (before - shift_px[frames] * 100.0 / eye_width_px)
        item = PlacedCue(cue, 1, 1, frames, fps, cue.box, np.full(len(frames), math.nan), after, math.nan)
        moved = float(np.max(np.abs(after - before)))
        if moved > 0.0005:
            item.reasons.append(f"moved with the ZDP shift from {before:+.2f} %W by up to {moved:.2f} %W")
        placed.append(item)
    return placed
