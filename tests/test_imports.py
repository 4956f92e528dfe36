"""The import graph: every module imports on its own, nothing imports upward, and there is no cycle.

The graph is read from each file's ``import`` statements (ast): its top-level imports for cycles (what runs
when the module is imported; ``if TYPE_CHECKING:`` blocks left out), every import, lazy ones in functions
included, for the layering rules (a lazy import is still an upward dependency).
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

TOP = ("comfortkit.pipeline", "comfortkit.reposition", "comfortkit.report", "comfortkit.commands", "comfortkit.cli")
"""The orchestration, the reports and the command line: what the building blocks below them never import."""

LAYERS = {
    "comfortkit.render": TOP + ("comfortkit.recipe",),
    "comfortkit.io": TOP,
    "comfortkit.comfort": TOP,
    "comfortkit.matchers": TOP,
    "comfortkit.qc": TOP,
    "comfortkit.report": ("comfortkit.commands", "comfortkit.cli"),
    "comfortkit.recipe": ("comfortkit.render", "comfortkit.commands", "comfortkit.cli"),
}
"""Package (or module) -> the modules (and everything under them) it must not import."""


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py")) if p.name != "__main__.py"}


def _is_type_checking(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def _imported(node: ast.AST) -> list[str]:
    """comfortkit modules one import statement names (``from a import b``: a.b when b is a module, else a)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names if alias.name.startswith("comfortkit")]
    if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith("comfortkit"):
        return [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in MODULES else node.module for a in node.names]
    return []


def imports(path: Path, top_level_only: bool) -> set[str]:
    """The comfortkit modules ``path`` imports."""
    found: set[str] = set()
    stack = list(ast.parse(path.read_text(encoding="utf-8")).body)
    while stack:
        node = stack.pop()
        if _is_type_checking(node):
            continue
        found.update(_imported(node))
        if top_level_only and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        stack.extend(ast.iter_child_nodes(node))
    return found


def _under(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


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


def test_every_module_imports_alone_in_a_fresh_interpreter():
    modules = [m for m in MODULES if not _needs_missing_library(m)]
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


def test_the_import_graph_has_no_cycle():
    graph = {m: {t for t in imports(p, top_level_only=True) if t in MODULES and t != m} for m, p in MODULES.items()}
    state: dict[str, str] = {}  # "open" while on the depth-first path, "done" after

    def visit(module: str, path: list[str]) -> None:
        state[module] = "open"
        for target in sorted(graph[module]):
            if state.get(target) == "open":
                cycle = path[path.index(target) :] + [module, target] if target in path else [module, target]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if target not in state:
                visit(target, path + [module])
        state[module] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [])


@pytest.mark.parametrize("lower", list(LAYERS))
def test_nothing_imports_upward(lower):
    upward = sorted(
        f"{m} imports {t}"
        for m, p in MODULES.items()
        if _under(m, lower)
        for t in imports(p, top_level_only=False)
        if any(_under(t, top) for top in LAYERS[lower])
    )
    assert not upward, upward


def test_the_graph_reader_sees_imports():
    """The checks above only mean something if the ast reader finds the imports a module really has."""
    assert "comfortkit.errors" in imports(MODULES["comfortkit.geometry"], top_level_only=True)
    assert "comfortkit.pipeline" in imports(MODULES["comfortkit.commands.analyze"], top_level_only=False)
    assert len(MODULES) > 50 and "comfortkit.render.hit" in MODULES
