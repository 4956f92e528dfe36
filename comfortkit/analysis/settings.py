"""What ``analyze`` is told: every setting of an analysis, checked before a file is opened, and what follows from
them alone (the matcher's signed search range, which frames are matched)."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from comfortkit import constants
from comfortkit.analysis.sampling import SAMPLING_MODES
from comfortkit.choices import spelled_out
from comfortkit.comfort import BudgetLimits, create_rule
from comfortkit.display import DISPLAY_PRESETS, Display
from comfortkit.errors import UserError
from comfortkit.matchers import DEFAULT_MATCHER, accepts, check, create, names
from comfortkit.matchers.base import Matcher
from comfortkit.qc.limits import QCLimits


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


def create_matcher(settings: AnalysisSettings) -> Matcher:
    """The settings' matcher, with its weights file where one is given (checked: only neural matchers take one)."""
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
