"""comfortkit: measure and fix the viewing comfort of stereoscopic 3D video.

The public Python API (everything a script needs; imported on first use, so ``import comfortkit`` stays cheap)::

    import comfortkit

    analysis = comfortkit.analyze("film_sbs.mp4", display="tv-55", budget="one-degree", analysis_fps=1.0)
    for shot in analysis.shots:
        print(shot.shot, shot.disp_p1_pct, shot.disp_p99_pct, shot.verdict)
    result = comfortkit.reposition("film_sbs.mp4", "tv-sky", "film.reposition")
    cues = comfortkit.place_subtitles("film_sbs.mp4", "film.srt", "film.subtitles").rows

Functions: :func:`analyze`, :func:`reposition`, :func:`place_subtitles`. Classes: ``Analysis``, ``AnalysisSettings``,
``Display``, ``Recipe``, ``RepositionResult``, ``SubtitleResult``, ``UserError``. Modules: ``bench`` (``run_bench``:
the ZDPShift protocol), ``matchers`` (``create``), ``synth`` (``generate_clip``: clips with exact ground truth from
the shipped pairs).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_ATTRIBUTES = {
    "Analysis": "comfortkit.analysis.result",
    "AnalysisSettings": "comfortkit.analysis.settings",
    "Display": "comfortkit.display",
    "DISPLAY_PRESETS": "comfortkit.display",
    "load_recipe": "comfortkit.repositioning.recipe",
    "Recipe": "comfortkit.repositioning.recipe",
    "RepositionResult": "comfortkit.repositioning.run",
    "SubtitleResult": "comfortkit.subtitling.run",
    "UserError": "comfortkit.errors",
}
"""Public names -> the module that defines them, imported when a name is first used (PEP 562)."""
_MODULES = {
    "bench": "comfortkit.groundtruth.zdpshift",
    "matchers": "comfortkit.matchers",
    "synth": "comfortkit.groundtruth.synth",
}
"""Public submodules by their API name -> the module."""

__all__ = [
    "DISPLAY_PRESETS",
    "Analysis",
    "AnalysisSettings",
    "Display",
    "Recipe",
    "RepositionResult",
    "SubtitleResult",
    "UserError",
    "__version__",
    "analyze",
    "bench",
    "load_recipe",
    "matchers",
    "place_subtitles",
    "reposition",
    "synth",
]

if TYPE_CHECKING:
    from collections.abc import Callable
    from pathlib import Path

    from comfortkit import matchers
    from comfortkit.analysis.result import Analysis
    from comfortkit.analysis.settings import AnalysisSettings
    from comfortkit.display import DISPLAY_PRESETS, Display
    from comfortkit.errors import UserError
    from comfortkit.groundtruth import synth
    from comfortkit.groundtruth import zdpshift as bench
    from comfortkit.repositioning.recipe import Recipe, load_recipe
    from comfortkit.repositioning.run import RepositionResult
    from comfortkit.subtitling.run import SubtitleResult


def analyze(
    path: str | Path,
    display: str | Display = "tv-65",
    budget: str = "sky",
    *,
    on_frame: Callable[[int, int], None] | None = None,
    **settings: Any,
) -> Analysis:
    """Analyse a stereo video (or photo pair) as ``comfort analyze`` does, without writing files.

    ``display``: a preset name (``DISPLAY_PRESETS``) or a :class:`Display`; ``budget``: a rule name;
    ``settings``: further :class:`AnalysisSettings` fields (``matcher``, ``analysis_fps``, ``layout``, ``qc`` …);
    ``on_frame(done, total)`` is called per decoded frame.
    """
    from comfortkit.analysis.run import analyze as run_analysis
    from comfortkit.analysis.settings import AnalysisSettings
    from comfortkit.display import Display, display_from_options

    target = display if isinstance(display, Display) else display_from_options(display)
    return run_analysis(path, AnalysisSettings(display=target, budget=budget, **settings), on_frame=on_frame)


def reposition(
    path: str | Path, recipe: str | Path | Recipe = "tv-sky", out: str | Path | None = None, **options: Any
) -> RepositionResult:
    """Analyse ``path``, plan its ZDP trajectory with ``recipe``, write what ``comfort reposition`` writes to ``out``.

    ``options``: those of ``comfortkit.repositioning.run.prepare_reposition`` (``dry_run``, ``out_layout``,
    ``anaglyph``, ``matcher`` …).
    """
    from comfortkit.repositioning.run import reposition as run_reposition

    return run_reposition(path, recipe, out, **options)


def place_subtitles(
    path: str | Path, subtitles: str | Path, out: str | Path | None = None, **options: Any
) -> SubtitleResult:
    """Place (or check) the depth of every cue of ``subtitles`` on the film ``path`` and write what
    ``comfort subtitles`` writes to ``out``.

    ``options``: those of ``comfortkit.subtitling.run.prepare_subtitles`` (``margin_pct``, ``move_cues``,
    ``burn``, ``depth`` …) and :class:`AnalysisSettings` fields (``display`` as a :class:`Display`, ``budget`` …).
    """
    from comfortkit.subtitling.run import place_subtitles as run_place_subtitles

    return run_place_subtitles(path, subtitles, out, **options)


def __getattr__(name: str) -> Any:
    if name == "__version__":  # read from the package metadata on first use (comfortkit/version.py)
        from comfortkit.version import package_version

        return package_version()
    if name in _MODULES:
        return importlib.import_module(_MODULES[name])
    if name in _ATTRIBUTES:
        return getattr(importlib.import_module(_ATTRIBUTES[name]), name)
    raise AttributeError(f"module 'comfortkit' has no attribute '{name}'")


def __dir__() -> list[str]:
    """The functions and modules first of all: the classes stay out of ``dir`` (and so out of ``help(comfortkit)``,
    which would print their generated methods before the functions); each is documented where it is defined."""
    return sorted(set(globals()) | set(_MODULES) | {"__version__"})
