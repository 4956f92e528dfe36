"""What ``analyze`` returns: the source, the display and budget, the frame table, the shots and their scores."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from comfortkit.analysis.cache import AnalysisCache
from comfortkit.analysis.frame_table import FrameTable
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.comfort import BudgetLimits
from comfortkit.comfort.scoring import ShotScore
from comfortkit.disparity import SearchRange
from comfortkit.display import Display
from comfortkit.io.source import StereoSource
from comfortkit.io.timecode import Clock
from comfortkit.qc.shot import ShotQC

PREVIEW_WIDTH_PX = 240
"""Width of the thumbnail and coarse disparity map kept per analysed frame for the report."""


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
    """The analysed frames: every statistic of analysis/statistics.py (QC's only with QC on) and the histograms."""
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
