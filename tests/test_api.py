"""The public Python API: every name of ``comfortkit.__all__`` resolves, and ``import comfortkit`` stays cheap."""

from __future__ import annotations

import pydoc
import subprocess
import sys

import numpy as np

import comfortkit

HEAVY = ("numpy", "cv2", "av", "scipy", "matplotlib", "torch", "scenedetect", "colour", "opentimelineio")


def test_import_comfortkit_loads_no_heavy_library():
    code = f"import sys, comfortkit; print(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}))"
    assert (
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip() == "[]"
    )


def test_every_public_name_resolves():
    for name in comfortkit.__all__:
        assert getattr(comfortkit, name) is not None, name
    assert callable(comfortkit.matchers.create) and callable(comfortkit.bench.run_bench)
    assert {"analyze", "reposition", "bench", "matchers", "synth", "__version__"} <= set(dir(comfortkit))


def test_help_leads_with_the_functions():
    text = pydoc.render_doc(comfortkit, renderer=pydoc.plaintext)
    assert "FUNCTIONS" in text and "CLASSES" not in text
    assert text.index("analyze(") < text.index("reposition(") and len(text.splitlines()) < 120


def test_reposition_is_the_function_whatever_was_imported_first():
    import comfortkit.repositioning.run as module

    assert comfortkit.reposition.__module__ == "comfortkit" and callable(comfortkit.reposition)
    assert module.prepare_reposition and module.Reposition  # the steps stay reachable in their module


def test_analyze_takes_a_display_by_name_or_as_an_object(tiny_clip, cache_dir):
    by_name = comfortkit.analyze(
        tiny_clip.path, display="tv-55", budget="one-degree", analysis_fps=1.0, qc=False, cache_root=cache_dir
    )
    own = comfortkit.Display("mine", 2.0, 3.0)
    by_object = comfortkit.analyze(tiny_clip.path, display=own, analysis_fps=1.0, qc=False, cache_root=cache_dir)
    assert by_name.display.name == "tv-55" and by_name.limits.rule == "one-degree"
    assert by_object.display == own and by_object.limits.rule == "sky"
    # the same pictures measure the same %W; the angles follow each display
    np.testing.assert_allclose(
        [s.disp_p99_pct for s in by_name.shots], [s.disp_p99_pct for s in by_object.shots], atol=0.2
    )
    assert not np.allclose([s.angle_p99_deg for s in by_name.shots], [s.angle_p99_deg for s in by_object.shots])
