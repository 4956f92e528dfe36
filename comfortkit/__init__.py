"""comfortkit: measure and fix the viewing comfort of stereoscopic 3D video.

The public Python API (everything a script needs; imported on first use, so ``import comfortkit`` stays cheap)::

    import comfortkit

    analysis = comfortkit.analyze("film_sbs.mp4", display="tv-55", budget="one-degree", analysis_fps=1.0)
    for shot in analysis.shots:
        print(shot.shot, shot.disp_p1_pct, shot.disp_p99_pct, shot.verdict)
    result = comfortkit.reposition("film_sbs.mp4", "tv-sky", "film.reposition")

``reposition`` is the module ``comfortkit.reposition`` (its steps: ``prepare_reposition``, ``Reposition``),
callable as its function ``reposition.reposition``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

_ATTRIBUTES = {
    "Analysis": "comfortkit.pipeline",
    "AnalysisSettings": "comfortkit.pipeline",
    "Display": "comfortkit.geometry",
    "DISPLAY_PRESETS": "comfortkit.geometry",
    "load_recipe": "comfortkit.recipe",
    "Recipe": "comfortkit.recipe",
    "RepositionResult": "comfortkit.reposition",
    "UserError": "comfortkit.errors",
}
"""Public names -> the module that defines them, imported when a name is first used (PEP 562)."""
_MODULES = ("bench", "matchers", "reposition", "synth")
"""Public submodules: ``bench.run_bench``, ``matchers.create``, ``reposition`` (callable), ``synth.generate_clip``
(clips with exact ground truth from the shipped pairs: ``synth.shipped_pair``, ``synth.SAMPLE_SHOTS``)."""

__all__ = [
    "DISPLAY_PRESETS",
    "Analysis",
    "AnalysisSettings",
    "Display",
    "Recipe",
    "RepositionResult",
    "UserError",
    "__version__",
    "analyze",
    "bench",
    "load_recipe",
    "matchers",
    "reposition",
    "synth",
]

if TYPE_CHECKING:
    from comfortkit import bench, matchers, reposition, synth
    from comfortkit.errors import UserError
    from comfortkit.geometry import DISPLAY_PRESETS, Display
    from comfortkit.pipeline import Analysis, AnalysisSettings
    from comfortkit.recipe import Recipe, load_recipe
    from comfortkit.reposition import RepositionResult


def analyze(path, display="tv-65", budget="sky", *, on_frame=None, **settings) -> Analysis:
    """Analyse a stereo video (or photo pair) as ``comfort analyze`` does, without writing files.

    ``display``: a preset name (``DISPLAY_PRESETS``) or a :class:`Display`; ``budget``: a rule name;
    ``settings``: further :class:`AnalysisSettings` fields (``matcher``, ``analysis_fps``, ``layout``, ``qc`` …);
    ``on_frame(done, total)`` is called per analysed frame.
    """
    from comfortkit.geometry import Display, display_from_options
    from comfortkit.pipeline import AnalysisSettings
    from comfortkit.pipeline import analyze as run_analysis

    target = display if isinstance(display, Display) else display_from_options(display)
    return run_analysis(path, AnalysisSettings(display=target, budget=budget, **settings), on_frame=on_frame)


def __getattr__(name: str):
    if name in _MODULES:
        return importlib.import_module(f"comfortkit.{name}")
    if name in _ATTRIBUTES:
        return getattr(importlib.import_module(_ATTRIBUTES[name]), name)
    raise AttributeError(f"module 'comfortkit' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
