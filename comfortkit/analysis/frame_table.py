"""The analysed frames as one table: a column per declared statistic (analysis/statistics.py), and their histograms.

The one representation of the analysed frames in ``Analysis``; frames.csv, the report, the shot scores and the
QC pooling read it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from comfortkit.analysis.shots import Shot
from comfortkit.analysis.statistics import STATISTICS, Statistic, from_source
from comfortkit.comfort.frame_stats import FrameStats
from comfortkit.comfort.histograms import Histograms, pooled_percentiles_pct
from comfortkit.display import Display
from comfortkit.io.timecode import Clock
from comfortkit.qc.frame import FrameQC

DERIVED: dict[str, Callable[[dict[str, np.ndarray], Histograms, Display], np.ndarray]] = {
    "angle_p1_deg": lambda columns, histograms, display: display.parallax_angle_deg(columns["disp_p1_pct"]),
    "angle_p99_deg": lambda columns, histograms, display: display.parallax_angle_deg(columns["disp_p99_pct"]),
    "divergent_share": lambda columns, histograms, display: histograms.share_below(-display.divergence_pct),
}
"""The ``display`` statistics, from the depth columns and the histograms (columns, histograms, display)."""


@dataclass(frozen=True)
class FrameTable:
    """Analysed frames in frame order: ``columns`` (name -> array, one per statistic; read as attributes too),
    ``histograms`` (one trimmed histogram per frame), ``qc_reasons`` (per frame; None without QC)."""

    columns: dict[str, np.ndarray]
    histograms: Histograms
    qc_reasons: tuple[str, ...] | None = None

    @classmethod
    def build(
        cls, stats: list[FrameStats], qc: list[FrameQC] | None, shots: list[Shot], display: Display, clock: Clock
    ) -> FrameTable:
        """From each frame's depth statistics (sorted by frame) and its QC measures (the same frames, or None)."""
        frame = np.array([s.frame for s in stats], dtype=np.int64)
        histograms = Histograms.of(stats)
        starts = np.array([s.start_frame for s in shots], dtype=np.int64)
        columns = {
            "frame": frame,
            "shot": np.searchsorted(starts, frame, side="right").astype(np.int64),
            "timecode": np.array([clock.timecode(int(f)) for f in frame], dtype=object),
        }
        records: dict[str, list[FrameStats] | list[FrameQC]] = {"depth": stats, "qc": qc or []}
        for statistic in STATISTICS:
            if statistic.source in records and (statistic.source != "qc" or qc is not None):
                columns[statistic.name] = np.array(
                    [getattr(r, statistic.name) for r in records[statistic.source]],
                    dtype=np.int64 if statistic.integer else np.float64,
                )
            elif statistic.source == "display":
                columns[statistic.name] = np.asarray(
                    DERIVED[statistic.name](columns, histograms, display), dtype=np.float64
                )
        if qc is not None:
            assert [q.frame for q in qc] == list(frame), "QC measures for other frames than the depth statistics"
            columns["qc_colour_fit"] = np.empty(len(qc), dtype=object)  # not a statistic: what correct.colour applies
            columns["qc_colour_fit"][:] = [q.colour_fit for q in qc]
        return cls(columns, histograms, tuple(q.reason for q in qc) if qc is not None else None)

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self.__dict__["columns"][name]
        except KeyError:
            raise AttributeError(f"FrameTable has no column '{name}'") from None

    def __len__(self) -> int:
        return len(self.columns["frame"])

    @property
    def has_qc(self) -> bool:
        return self.qc_reasons is not None

    def statistics(self) -> list[Statistic]:
        """The statistics this table holds, in frames.csv's order."""
        return [s for s in STATISTICS if s.name in self.columns]

    def rows(self, first_frame: int, last_frame: int) -> FrameTable:
        """The analysed frames from ``first_frame`` to ``last_frame`` (inclusive), e.g. a shot's."""
        frames = self.columns["frame"]
        chosen = slice(
            int(np.searchsorted(frames, first_frame, side="left")),
            int(np.searchsorted(frames, last_frame, side="right")),
        )
        return FrameTable(
            {name: values[chosen] for name, values in self.columns.items()},
            self.histograms[chosen],
            self.qc_reasons[chosen] if self.qc_reasons is not None else None,
        )

    def usable(self) -> np.ndarray:
        """Rows with depth statistics (enough valid pixels)."""
        return np.isfinite(self.columns["disp_p50_pct"])

    def held(self) -> np.ndarray:
        """Rows holding the measures of an earlier matched frame (``measured_frame``; sampling.py)."""
        return self.columns["measured_frame"] != self.columns["frame"]

    def pooled(self) -> dict[str, float]:
        """Each pooled statistic over these rows (a shot's), as its declaration says; NaN where nothing to pool."""
        usable = self.usable()
        out: dict[str, float] = {}
        percentiles = [s for s in from_source("depth") if s.pool == "percentile"]
        pooled_histograms = self.histograms[usable]
        ranks = [s.percentile for s in percentiles if s.percentile is not None]  # each has one (Statistic's check)
        values = pooled_percentiles_pct(pooled_histograms.summed(), ranks)
        out |= {s.name: float(v) for s, v in zip(percentiles, values, strict=True)}
        for statistic in self.statistics():
            if statistic.pool in (None, "percentile"):
                continue
            column = self.columns[statistic.name]
            if statistic.source == "qc":
                chosen = column[np.isfinite(column)] if not statistic.integer else column
            else:
                chosen = column if statistic.over_all_frames else column[usable]
            out[statistic.name] = _pool(statistic.pool, chosen, pooled_histograms.totals())
        return out


def _pool(how: str, values: np.ndarray, valid_pixels: np.ndarray) -> float:
    if how == "sum":
        return int(values.sum())
    if values.size == 0:
        return float("nan")
    if how == "pixel_mean":
        return float(np.average(values, weights=np.maximum(1, valid_pixels)))
    pools: dict[str, Callable[[np.ndarray], Any]] = {"mean": np.mean, "max": np.max, "median": np.median}
    return float(pools[how](values))
