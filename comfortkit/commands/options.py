"""Options shared by several commands (display, budget), so each is declared once.

Their choices are the registries' names (``comfortkit.registry``), read here without numpy, OpenCV
or torch so that ``comfort --help`` stays cheap.
"""

from __future__ import annotations

import typer

from comfortkit import constants
from comfortkit.comfort import BUDGET_RULES
from comfortkit.errors import UserError
from comfortkit.io.layout import LAYOUTS
from comfortkit.matchers import DEFAULT_MATCHER, MATCHERS
from comfortkit.registry import spelled_out


def parse_numbers(text: str, option: str, example: str) -> list[float]:
    """Comma-separated numbers of an option, or a UserError naming the option and an example."""
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UserError(f"{option} takes numbers separated by commas (e.g. {example}), not '{text}'.") from None


DisplayOption = typer.Option(constants.DISPLAY, "--display", help="Display preset (see `comfort displays`).")
ScreenWidthOption = typer.Option(None, "--screen-width-m", help="Screen width in metres (overrides the preset).")
ViewingDistanceOption = typer.Option(
    None, "--viewing-distance-m", help="Viewing distance in metres (overrides the preset)."
)
EyeSeparationOption = typer.Option(
    None, "--eye-separation-m", help="Eye separation in metres (default 0.063; children >= 0.040)."
)
BudgetOption = typer.Option(
    constants.BUDGET, "--budget", help=f"Comfort budget: {spelled_out(BUDGET_RULES)} (see `comfort budgets`)."
)


# Reading and matching the input: shared by `analyze` and `reposition`, which share the cache.
RightOption = typer.Option(None, "--right", help="Right eye's video, when each eye is its own file.")
LayoutOption = typer.Option(
    constants.LAYOUT,
    "--layout",
    help=f"Input packing: {spelled_out(['auto', *LAYOUTS])} (auto: container metadata, else compare the halves).",
)
SwapEyesOption = typer.Option(False, "--swap-eyes", help="The first view in the frame is the right eye.")
MatcherOption = typer.Option(
    DEFAULT_MATCHER, "--matcher", help=f"Signed matcher: {spelled_out(MATCHERS)} (see `comfort matchers`)."
)
WeightsOption = typer.Option(
    None,
    "--weights",
    help="Weights for a neural matcher (see `comfort matchers`): a RAFT-Stereo .pth or a `comfort train` checkpoint.",
)
AnalysisFpsOption = typer.Option(
    constants.ANALYSIS_FPS,
    "--analysis-fps",
    help="Frames per second of video that are matched (every frame is still seen by the cut detector).",
)
SamplingOption = typer.Option(
    constants.SAMPLING,
    "--sampling",
    help="adaptive: a frame due for matching in a still stretch holds the last matched frame's measures "
    "(frames.csv: measured_frame); fixed: every due frame is matched.",
)
WidthOption = typer.Option(
    constants.MATCHING_WIDTH_PX, "--width", "--width-px", help="Matching width in px (each eye is scaled to it)."
)
CutsOption = typer.Option(
    None, "--cuts", help="Cut list: one frame number (0-based, first frame of a shot) per line, instead of detection."
)
CutThresholdOption = typer.Option(
    constants.CUT_THRESHOLD, "--cut-threshold", help="PySceneDetect ContentDetector threshold."
)
CacheDirOption = typer.Option(
    None,
    "--cache-dir",
    help=(
        "Per-frame analysis cache, shared by analyze and reposition "
        "(default: $COMFORTKIT_CACHE_DIR or ~/.cache/comfortkit)."
    ),
)
