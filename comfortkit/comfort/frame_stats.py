"""Per-frame disparity statistics: robust percentiles, behind share, window violations, histogram.

Display-independent (all in %W of the eye width), so a cached frame serves any display;
angles and divergence are derived per display (frame_table.DERIVED). The statistics are declared in statistics.py.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from comfortkit.analysis.statistics import from_source, record_class
from comfortkit.comfort.histograms import trimmed_histogram
from comfortkit.constants import BEHIND_THRESHOLD_PX
from comfortkit.disparity import Disparity, SearchRange

if TYPE_CHECKING:
    from comfortkit.analysis.statistics import Record

PERCENTILES = (1, 5, 50, 95, 99)
FRONT_THRESHOLD_PX = 0.5
WINDOW_EDGE_BAND_PCT = 2.0
"""Width of the frame-edge band, in %W, in which in-front content violates the stereo window."""
RANGE_EDGE_PX = 1.0
"""Pixels this close (px at the matching width) to an end of the search range count as at its edge."""
MIN_VALID_SHARE = 0.02
"""Below this share of valid pixels a frame's statistics are not computed (NaN)."""


if TYPE_CHECKING:

    class FrameStats(Record):
        histogram_first_bin: int
        histogram: np.ndarray

else:
    FrameStats = record_class(
        "FrameStats",
        __name__,
        "depth",
        "Depth statistics of one analysed frame (analysis/statistics.py); "
        "disparities in %W of the per-eye width, ``histogram``: counts in HISTOGRAM_EDGES_PCT bins from bin "
        "``histogram_first_bin`` on (histograms.trimmed_histogram).",
        (("histogram_first_bin", int), ("histogram", np.ndarray)),
    )


def frame_stats(frame: int, time_s: float, disparity: Disparity, search: SearchRange | None = None) -> FrameStats:
    """Statistics of a matched frame over its valid pixels (p1/p99 are the robust extremes).

    ``range_edge_share``: valid pixels within RANGE_EDGE_PX of either end of the matcher's
    ``search`` range, where content beyond the range piles up (0 without a range).
    """
    width = disparity.width_px
    pct = disparity.px * np.float32(100.0 / width)
    valid = disparity.valid & np.isfinite(pct)
    values = pct[valid]
    valid_share = float(valid.mean())
    first_bin, histogram = trimmed_histogram(values)
    kept = {"histogram_first_bin": first_bin, "histogram": histogram}
    if valid_share < MIN_VALID_SHARE:
        unmeasured = dict.fromkeys((s.name for s in from_source("depth")), float("nan"))
        return FrameStats(
            **unmeasured
            | kept
            | {"frame": frame, "time_s": time_s, "measured_frame": frame, "valid_share": valid_share}
        )
    p1, p5, p50, p95, p99 = (float(v) for v in np.percentile(values, PERCENTILES))
    behind = float((values < BEHIND_THRESHOLD_PX * 100.0 / width).mean())
    band = max(1, int(round(width * WINDOW_EDGE_BAND_PCT / 100.0)))
    at_edge = 0.0
    if search is not None:
        px = disparity.px[valid]
        at_edge = float(((px <= search.min_px + RANGE_EDGE_PX) | (px >= search.max_px - RANGE_EDGE_PX)).mean())
    return FrameStats(
        frame=frame,
        time_s=time_s,
        measured_frame=frame,
        disp_p1_pct=p1,
        disp_p5_pct=p5,
        disp_p50_pct=p50,
        disp_p95_pct=p95,
        disp_p99_pct=p99,
        behind_share=behind,
        valid_share=valid_share,
        window_left_share=_front_share(disparity, slice(0, band)),
        window_right_share=_front_share(disparity, slice(width - band, width)),
        range_edge_share=at_edge,
        **kept,
    )


def _front_share(disparity: Disparity, columns: slice) -> float:
    """Share of the valid pixels in a column band that are in front of the screen."""
    valid = disparity.valid[:, columns]
    if not valid.any():
        return 0.0
    return float((disparity.px[:, columns][valid] > FRONT_THRESHOLD_PX).mean())
