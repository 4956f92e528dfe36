"""Every per-frame statistic, declared once: name (its column in ``Analysis.frames`` and frames.csv), unit, where it
comes from and how a shot pools it.

Adding a statistic is one ``Statistic`` in STATISTICS plus the code that computes it: ``comfort/frame_stats.py``
(``depth``), ``qc/frame.py`` (``qc``) or ``frame_table.DERIVED`` (``display``). The per-frame records, the
cache entry, the frame table, frames.csv and the shot pooling (``frame_table.FrameTable.pooled``) follow from it.
"""

from __future__ import annotations

from dataclasses import dataclass, make_dataclass
from typing import TYPE_CHECKING, Any, ClassVar

if TYPE_CHECKING:
    from dataclasses import Field

SOURCES = ("key", "depth", "shot", "clock", "display", "qc")
"""key: the frame index; depth: measured on the disparity map (comfort/frame_stats.py, cached, display-independent);
shot: the shot the frame is in; clock: from the file's timecode; display: derived for the analysis' display;
qc: between-the-eyes measures (qc/frame.py, cached)."""
POOLS = (None, "percentile", "mean", "pixel_mean", "max", "median", "sum")
"""How a shot pools a statistic over its usable frames (those with depth statistics; for qc, those that measured
it): percentile from the summed disparity histograms, mean, mean weighted by the valid pixels, max, median, sum."""


@dataclass(frozen=True)
class Statistic:
    """One per-frame statistic."""

    name: str
    unit: str
    """``frame``, ``s``, ``%W``, ``deg``, ``px``, ``pct``, ``share`` (0..1), ``ratio``, ``delta_e``, ``count`` or
    ``text``.
    """
    source: str
    pool: str | None = None
    percentile: float | None = None
    """The percentile a ``percentile`` pool takes from the shot's summed histograms."""
    over_all_frames: bool = False
    """Pool over every analysed frame, also those without depth statistics (NaN rows are then not skipped)."""
    integer: bool = False

    def __post_init__(self) -> None:
        assert self.source in SOURCES and self.pool in POOLS, self
        assert (self.pool == "percentile") == (self.percentile is not None), self


STATISTICS = (
    Statistic("frame", "frame", "key", integer=True),
    Statistic("time_s", "s", "depth"),
    Statistic("timecode", "text", "clock"),
    Statistic("shot", "count", "shot", integer=True),
    Statistic("disp_p1_pct", "%W", "depth", "percentile", percentile=1),
    Statistic("disp_p5_pct", "%W", "depth", "percentile", percentile=5),
    Statistic("disp_p50_pct", "%W", "depth", "percentile", percentile=50),
    Statistic("disp_p95_pct", "%W", "depth", "percentile", percentile=95),
    Statistic("disp_p99_pct", "%W", "depth", "percentile", percentile=99),
    Statistic("behind_share", "share", "depth", "mean"),
    Statistic("valid_share", "share", "depth", "mean", over_all_frames=True),
    Statistic("angle_p1_deg", "deg", "display"),
    Statistic("angle_p99_deg", "deg", "display"),
    Statistic("divergent_share", "share", "display", "pixel_mean"),
    Statistic("window_left_share", "share", "depth", "max"),
    Statistic("window_right_share", "share", "depth", "max"),
    Statistic("range_edge_share", "share", "depth", "max"),
    Statistic("measured_frame", "frame", "depth", integer=True),
    Statistic("vertical_px", "px", "qc", "median"),
    Statistic("vertical_p95_px", "px", "qc", "median"),
    Statistic("roll_deg", "deg", "qc", "median"),
    Statistic("scale_pct", "pct", "qc", "median"),
    Statistic("keystone", "px", "qc", "median"),
    Statistic("luma_ratio", "ratio", "qc", "median"),
    Statistic("colour_delta_e2000", "delta_e", "qc", "median"),
    Statistic("sharpness_ratio", "ratio", "qc", "median"),
    Statistic("feature_matches", "count", "qc", integer=True),
    Statistic("order_votes_in", "count", "qc", "sum", integer=True),
    Statistic("order_votes_swapped", "count", "qc", "sum", integer=True),
)
"""In frames.csv's column order."""
BY_NAME = {s.name: s for s in STATISTICS}


def from_source(*sources: str) -> tuple[Statistic, ...]:
    """The statistics from these sources, in declaration order."""
    return tuple(s for s in STATISTICS if s.source in sources)


if TYPE_CHECKING:

    class Record:
        """What the type check knows of a ``record_class`` class, whose fields make_dataclass adds at run time: a
        frozen dataclass with ``frame``, its other fields read by name (the modules that make one declare its
        ``extra`` fields on a subclass)."""

        __dataclass_fields__: ClassVar[dict[str, Field[Any]]]
        frame: int

        def __init__(self, **fields: Any) -> None: ...

        def __getattr__(self, name: str) -> Any: ...


def record_class(name: str, module: str, source: str, doc: str, extra: tuple = ()) -> type:
    """A frozen dataclass (of ``module``) with ``frame`` and one field per statistic of ``source``, then ``extra``."""
    fields = [("frame", int)] + [(s.name, int if s.integer else float) for s in from_source(source)]
    cls = make_dataclass(name, [*fields, *extra], frozen=True, namespace={"__doc__": doc})
    cls.__module__ = module  # make_dataclass's own ``module`` argument is Python >= 3.12
    return cls
