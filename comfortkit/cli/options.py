"""Options shared by several commands (display, budget), so each is declared once.

Their choices are the registries' names (``comfortkit.choices``), read here without numpy, OpenCV
or torch so that ``comfort --help`` stays cheap.
"""

from __future__ import annotations

import typer

from comfortkit import constants
from comfortkit.choices import spelled_out
from comfortkit.comfort import BUDGET_RULES
from comfortkit.errors import UserError
from comfortkit.io.layout import LAYOUTS
from comfortkit.matchers import DEFAULT_MATCHER, MATCHERS


def parse_numbers(text: str, option: str, example: str) -> list[float]:
    """Comma-separated numbers of an option, or a UserError naming the option and an example."""
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"{option} takes numbers separated by commas (e.g. {example}), not '{text}'.") from None


INPUT = "Input"
DISPLAY_AND_BUDGET = "Display and budget"
ANALYSIS = "Analysis"
QC = "QC"
OUTPUTS = "Outputs"
PERFORMANCE = "Performance"
"""The help panels (``rich_help_panel``) that `comfort analyze --help` and its kin group their options into."""


DisplayOption = typer.Option(
    constants.DISPLAY,
    "--display",
    metavar="NAME",
    help="Display preset (see `comfort displays`).",
    rich_help_panel=DISPLAY_AND_BUDGET,
)
ScreenWidthOption = typer.Option(
    None, "--screen-width-m", help="Screen width in metres (overrides the preset).", rich_help_panel=DISPLAY_AND_BUDGET
)
ViewingDistanceOption = typer.Option(
    None,
    "--viewing-distance-m",
    help="Viewing distance in metres (overrides the preset).",
    rich_help_panel=DISPLAY_AND_BUDGET,
)
EyeSeparationOption = typer.Option(
    None,
    "--eye-separation-m",
    help="Eye separation in metres (default 0.063; children >= 0.040).",
    rich_help_panel=DISPLAY_AND_BUDGET,
)
BudgetOption = typer.Option(
    constants.BUDGET,
    "--budget",
    metavar="NAME",
    help=f"{spelled_out(BUDGET_RULES)} (see `comfort budgets`).",
    rich_help_panel=DISPLAY_AND_BUDGET,
)


# Reading and matching the input: shared by `analyze` and `reposition`, which share the cache.
RightOption = typer.Option(
    None, "--right", metavar="FILE", help="Right eye's video, when each eye is its own file.", rich_help_panel=INPUT
)
LayoutOption = typer.Option(
    constants.LAYOUT,
    "--layout",
    metavar="NAME",
    help=f"{spelled_out(['auto', *LAYOUTS])} (auto: the metadata, else the halves compared).",
    rich_help_panel=INPUT,
)
SwapEyesOption = typer.Option(
    False, "--swap-eyes", help="The first view in the frame is the right eye.", rich_help_panel=INPUT
)
MatcherOption = typer.Option(
    DEFAULT_MATCHER,
    "--matcher",
    metavar="NAME",
    help=f"Signed matcher: {spelled_out(MATCHERS)}.",
    rich_help_panel=ANALYSIS,
)
WeightsOption = typer.Option(
    None,
    "--weights",
    metavar="FILE",
    help="A neural matcher's weights: a RAFT-Stereo .pth or a `comfort train` checkpoint.",
    rich_help_panel=ANALYSIS,
)
AnalysisFpsOption = typer.Option(
    constants.ANALYSIS_FPS,
    "--analysis-fps",
    help="Frames matched per second of video (the cut detector sees every frame).",
    rich_help_panel=ANALYSIS,
)
SamplingOption = typer.Option(
    constants.SAMPLING,
    "--sampling",
    metavar="MODE",
    help="adaptive: a still stretch reuses the last match; fixed: every due frame is matched.",
    rich_help_panel=ANALYSIS,
)
WidthOption = typer.Option(
    constants.MATCHING_WIDTH_PX,
    "--width",
    "--width-px",
    help="Matching width in px (each eye is scaled to it).",
    rich_help_panel=ANALYSIS,
)
CutsOption = typer.Option(
    None,
    "--cuts",
    metavar="FILE",
    help="Cut list instead of detection: each shot's first frame (0-based) per line.",
    rich_help_panel=ANALYSIS,
)
CutThresholdOption = typer.Option(
    constants.CUT_THRESHOLD,
    "--cut-threshold",
    help="PySceneDetect ContentDetector threshold.",
    rich_help_panel=ANALYSIS,
)
CacheDirOption = typer.Option(
    None,
    "--cache-dir",
    metavar="DIR",
    help="Analysis cache (default: $COMFORTKIT_CACHE_DIR or ~/.cache/comfortkit).",
    rich_help_panel=PERFORMANCE,
)
