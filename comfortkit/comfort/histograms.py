"""Disparity histograms of analysed frames, kept trimmed to their occupied bins.

A frame's disparities span a few %W, so of the 5000 bins over ±50 %W it fills a few hundred: each
frame keeps its first occupied bin and the counts up to its last (about 1 KB instead of 20 KB), and
``Histograms`` holds a film's frames as one flat array, so memory follows the content's depth range,
not 5000 bins per frame.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Protocol

import numpy as np

HISTOGRAM_EDGES_PCT = np.linspace(-50.0, 50.0, 5001)
"""0.02 %W bins over ±50 %W: fine enough to pool shot percentiles to well under 0.1 %W."""
BINS = len(HISTOGRAM_EDGES_PCT) - 1
BAR_BINS = 5
"""Bins pooled into one bar where the reports draw a histogram (0.02 %W bins -> 0.1 %W bars)."""
BAR_EDGES_PCT = HISTOGRAM_EDGES_PCT[::BAR_BINS]
BAR_MARGIN_PCT = 1.5
"""A drawn histogram shows the shot's p1..p99 and this much either side (%W)."""


def trimmed_histogram(values_pct: np.ndarray) -> tuple[int, np.ndarray]:
    """(first occupied bin, int32 counts from it to the last occupied bin) of disparities in %W
    (clipped to ±50 %W); (0, empty) when there are none."""
    dense = np.histogram(np.clip(values_pct, HISTOGRAM_EDGES_PCT[0], HISTOGRAM_EDGES_PCT[-1]), HISTOGRAM_EDGES_PCT)[0]
    occupied = np.flatnonzero(dense)
    if not occupied.size:
        return 0, np.zeros(0, dtype=np.int32)
    return int(occupied[0]), dense[occupied[0] : occupied[-1] + 1].astype(np.int32)


class HistogramRow(Protocol):
    """One frame's trimmed histogram, as FrameStats holds it (frame_stats.py imports this module)."""

    histogram_first_bin: int
    histogram: np.ndarray


class Histograms:
    """Many frames' trimmed histograms: row ``i`` holds ``counts[offsets[i]:offsets[i+1]]`` from bin
    ``first_bins[i]`` on."""

    def __init__(self, first_bins: np.ndarray, offsets: np.ndarray, counts: np.ndarray):
        self.first_bins, self.offsets, self.counts = first_bins, offsets, counts

    @classmethod
    def of(cls, frames: Iterable[HistogramRow]) -> Histograms:
        """From each frame's ``histogram_first_bin`` and ``histogram`` (FrameStats)."""
        rows = [(frame.histogram_first_bin, frame.histogram) for frame in frames]
        return cls.of_rows(rows)

    @classmethod
    def of_rows(cls, rows: list[tuple[int, np.ndarray]]) -> Histograms:
        """From (first bin, counts) pairs, one per frame."""
        lengths = np.array([len(counts) for _, counts in rows], dtype=np.int64)
        return cls(
            np.array([first for first, _ in rows], dtype=np.int64),
            np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
            np.concatenate([counts for _, counts in rows]).astype(np.int32) if rows else np.zeros(0, np.int32),
        )

    def __len__(self) -> int:
        return len(self.first_bins)

    def __getitem__(self, rows: slice | np.ndarray) -> Histograms:
        """The chosen rows (a slice, a boolean mask or indices), in order."""
        chosen = np.arange(len(self))[rows]
        return Histograms.of_rows([self.row(int(i)) for i in chosen])

    def row(self, i: int) -> tuple[int, np.ndarray]:
        return int(self.first_bins[i]), self.counts[self.offsets[i] : self.offsets[i + 1]]

    def totals(self) -> np.ndarray:
        """Pixels counted per row (its valid pixels)."""
        cumulative = self._cumulative()
        return cumulative[self.offsets[1:]] - cumulative[self.offsets[:-1]]

    def summed(self) -> np.ndarray:
        """All rows added up over the full BINS bins (int64)."""
        total = np.zeros(BINS, dtype=np.int64)
        for i in range(len(self)):
            first, counts = self.row(i)
            total[first : first + len(counts)] += counts
        return total

    def share_below(self, threshold_pct: float) -> np.ndarray:
        """Per row, the share of its pixels with disparity below ``threshold_pct`` (bin resolution)."""
        cut = max(0, int(np.searchsorted(HISTOGRAM_EDGES_PCT, threshold_pct)) - 1)
        lengths = np.diff(self.offsets)
        kept = np.clip(cut - self.first_bins, 0, lengths)
        cumulative = self._cumulative()
        below = cumulative[self.offsets[:-1] + kept] - cumulative[self.offsets[:-1]]
        return below / np.maximum(1, self.totals())

    def _cumulative(self) -> np.ndarray:
        return np.concatenate([[0], np.cumsum(self.counts, dtype=np.int64)])


def bar_shares_pct(counts: np.ndarray) -> np.ndarray:
    """Share (%) of the pixels counted in ``counts`` (BINS bins, e.g. ``Histograms.summed()``) in each bar between
    BAR_EDGES_PCT; zeros when nothing was counted."""
    bars = np.asarray(counts, dtype=np.float64).reshape(-1, BAR_BINS).sum(axis=1)
    return bars / max(1.0, bars.sum()) * 100


def pooled_percentiles_pct(counts: np.ndarray, percentiles: Sequence[float]) -> np.ndarray:
    """Percentiles (%W) of all pixels counted in ``counts`` (BINS bins, e.g. ``Histograms.summed()``).

    Linear interpolation inside the 0.02 %W bin that holds each rank; NaN when nothing was counted.
    """
    counts = np.asarray(counts, dtype=np.int64)
    total = counts.sum()
    if total == 0:
        return np.full(len(percentiles), np.nan)
    cumulative = np.concatenate([[0], np.cumsum(counts)])
    ranks = np.asarray(percentiles, dtype=np.float64) / 100.0 * total
    return np.interp(ranks, cumulative, HISTOGRAM_EDGES_PCT)
