"""The import graph: every module imports on its own, there is no cycle, nothing imports upward, and no private name
crosses a module boundary.

The graph is read from every ``import`` statement of every file (ast), those inside functions and ``if TYPE_CHECKING:``
blocks included: a lazy import that closes a cycle is still a cycle, and a type hint is still a dependency.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from importlib.util import find_spec
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "comfortkit"

LAYERS = (
    ("comfortkit.errors", "comfortkit.version"),
    ("comfortkit.choices", "comfortkit.constants", "comfortkit.disparity"),
    ("comfortkit.display",),
    ("comfortkit.runtime",),
    ("comfortkit.io",),
    ("comfortkit.neural",),
    ("comfortkit.matchers",),
    ("comfortkit.render",),
    ("comfortkit.comfort", "comfortkit.qc"),
    ("comfortkit.analysis",),
    ("comfortkit.repositioning", "comfortkit.subtitling"),
    ("comfortkit.report",),
    ("comfortkit.repositioning.run", "comfortkit.subtitling.run"),
    ("comfortkit.groundtruth",),
    ("comfortkit.cli",),
    ("comfortkit", "comfortkit.__main__"),
)
"""The stages from the bottom up: a module imports from its own layer and those below it, never from one above.
A module belongs to the layer of the longest name that contains it (``repositioning.run``, which analyses, plans,
renders and reports, sits above the reports that ``repositioning``'s plan feeds)."""

ALLOWED_UPWARD = {
    ("comfortkit.comfort", "comfortkit.analysis.statistics"): "per-frame measures are declared in the statistics table",
    ("comfortkit.qc", "comfortkit.analysis.statistics"): "per-frame measures are declared in the statistics table",
    ("comfortkit.comfort", "comfortkit.analysis.frame_table"): "a shot's score reads its rows of the frame table",
    ("comfortkit.qc", "comfortkit.analysis.frame_table"): "a shot's QC reads its rows of the frame table",
    ("comfortkit.comfort", "comfortkit.analysis.shots"): "a shot's score is of a Shot",
    ("comfortkit.qc", "comfortkit.analysis.shots"): "a shot's QC is of a Shot",
}
"""(importer prefix, imported module) -> why: the analysis' data model (statistics, frame table, shots), which the
measures are declared in and read from, and nothing else of the analysis."""

PLUGIN_LOADS = ("comfortkit.choices",)
"""Modules that import by name at run time (``importlib.import_module``): the registry's plug-ins, each a matcher,
budget rule, layout or anaglyph method that the listings name without importing."""


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imported(node: ast.AST) -> list[tuple[str, str | None]]:
    """(comfortkit module, name taken from it or None) for one import statement (``from a import b``: a.b when b is
    a module)."""
    if isinstance(node, ast.Import):
        return [(alias.name, None) for alias in node.names if alias.name.startswith("comfortkit")]
    if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("comfortkit"):
        return [
            (f"{node.module}.{a.name}", None) if f"{node.module}.{a.name}" in MODULES else (node.module, a.name)
            for a in node.names
        ]
    return []


def imports(path: Path) -> set[tuple[str, str | None]]:
    """Every (module, name) ``path`` imports, wherever the statement stands."""
    return {found for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))) for found in _imported(node)}


def layer(module: str) -> int:
    best = max((prefix for group in LAYERS for prefix in group if _under(module, prefix)), key=len)
    return next(i for i, group in enumerate(LAYERS) if best in group)


def _under(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def graph() -> dict[str, set[str]]:
    return {m: {t for t, _ in imports(p) if t in MODULES and t != m} for m, p in MODULES.items()}


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``edges`` (module -> the modules it imports), as a path that ends where it starts."""
    state: dict[str, str] = {}  # "open" while on the depth-first path, "done" after

    def visit(module: str, path: list[str]) -> list[str] | None:
        state[module] = "open"
        for target in sorted(edges[module]):
            if state.get(target) == "open":
                return path[path.index(target) :] + [module, target] if target in path else [module, target]
            if target not in state and (cycle := visit(target, path + [module])):
                return cycle
        state[module] = "done"
        return None

    for module in sorted(edges):
        if module not in state and (cycle := visit(module, [])):
            return cycle
    return None


def _needs_missing_library(module: str) -> str | None:
    if _under(module, "comfortkit.neural") or module == "comfortkit.matchers.raft":
        return None if find_spec("torch") else "torch"
    return None


THIRD_PARTY = (
    "numpy",
    "scipy.optimize",
    "scipy.sparse",
    "scipy.ndimage",
    "cv2",
    "av",
    "matplotlib.pyplot",
    "rich",
    "typer",
    "PIL.Image",
    "skimage",
    "colour",
    "opentimelineio",
    "scenedetect",
    "torch",
)
"""Loaded once before the children fork (speed only): each child still imports its comfortkit module first."""

IMPORT_EACH_ALONE = """
import importlib, json, multiprocessing, sys
for library in sys.argv[1].split(","):
    try:
        importlib.import_module(library)
    except ImportError:
        pass
assert not [m for m in sys.modules if m.split(".")[0] == "comfortkit"]

def import_alone(module):
    try:
        importlib.import_module(module)
        return module, None
    except BaseException as error:
        return module, f"{type(error).__name__}: {error}"

with multiprocessing.get_context("fork").Pool(4, maxtasksperchild=1) as pool:  # a fresh process per module
    print(json.dumps(dict(pool.map(import_alone, sys.argv[2:], chunksize=1))))
"""


@pytest.mark.slow  # a fresh process for each of the package's modules: about 15 s of the default run's 4 minutes
def test_every_module_imports_alone_in_a_fresh_interpreter():
    modules = [m for m in MODULES if not _needs_missing_library(m) and m != "comfortkit.__main__"]
    result = subprocess.run(
        [sys.executable, "-c", IMPORT_EACH_ALONE, ",".join(THIRD_PARTY), *modules],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    outcome = json.loads(result.stdout.splitlines()[-1])
    assert sorted(outcome) == sorted(modules)
    failures = {m: error for m, error in outcome.items() if error}
    assert not failures, failures


def test_the_import_graph_has_no_cycle_even_through_imports_inside_functions():
    cycle = find_cycle(graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_a_cycle_closed_inside_a_function_is_found(tmp_path):
    """The reader above sees a cycle that only a function-level import closes (planted in a copy of the graph)."""
    planted = tmp_path / "planted.py"
    planted.write_text("def late():\n    from comfortkit.analysis.run import analyze\n    return analyze\n")
    edges = graph()
    edges["comfortkit.errors"] = edges["comfortkit.errors"] | {t for t, _ in imports(planted)}
    cycle = find_cycle(edges)
    assert cycle is not None and cycle[0] == cycle[-1] and "comfortkit.errors" in cycle


def test_nothing_imports_upward():
    upward = sorted(
        f"{m} imports {t}"
        for m, edges in graph().items()
        for t in edges
        if layer(t) > layer(m) and not any(_under(m, a) and t == b for a, b in ALLOWED_UPWARD)
    )
    assert not upward, upward


def test_every_module_is_in_a_layer():
    assert all(isinstance(layer(m), int) for m in MODULES)
    assert layer("comfortkit.repositioning.run") > layer("comfortkit.report") > layer("comfortkit.repositioning.zdp")


def test_no_private_name_is_imported_from_another_module():
    private = sorted(
        f"{m} imports {t}.{name}"
        for m, p in MODULES.items()
        for t, name in imports(p)
        if name and name.startswith("_") and not name.startswith("__") and t != m
    )
    assert not private, private


def test_only_the_registry_imports_by_name():
    by_name = sorted(m for m, p in MODULES.items() if "import_module(" in p.read_text(encoding="utf-8"))
    assert set(by_name) <= {*PLUGIN_LOADS, "comfortkit"}, by_name


def test_the_graph_reader_sees_imports_at_every_depth():
    """The checks above only mean something if the ast reader finds the imports a module really has."""
    assert ("comfortkit.errors", "UserError") in imports(MODULES["comfortkit.display"])
    lazy = imports(MODULES["comfortkit"])  # the API's imports all stand inside functions or TYPE_CHECKING
    assert ("comfortkit.analysis.run", "analyze") in lazy and ("comfortkit.repositioning.run", "reposition") in lazy
    assert len(MODULES) > 50 and "comfortkit.render.hit" in MODULES
