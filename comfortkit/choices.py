"""Named choices (matchers, budget rules, layouts, anaglyph methods, displays, recipes), looked up one way.

Each kind is an explicit mapping in one known place: ``matchers.registry.MATCHERS``,
``comfort.budget.BUDGET_RULES``, ``io.layout.LAYOUTS``, ``render.anaglyph_methods.METHODS``,
``geometry.DISPLAY_PRESETS`` and ``recipe.shipped_recipes()`` (the files in ``recipes/``). Commands read
them through :func:`lookup` and build their help text with :func:`spelled_out`, so adding an entry
needs no other edit. This module and those mappings import no numpy, OpenCV or torch (``comfort
--help`` reads them); an implementation that needs one is a :class:`Plugin`, imported when built.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from comfortkit.errors import UserError

Value = TypeVar("Value")


@dataclass(frozen=True)
class Plugin:
    """An implementation named by module and attribute, imported on first use (start-up speed: its module
    may import OpenCV or torch), with the one-line description the listings show."""

    module: str
    attribute: str
    description: str

    def load(self) -> Any:
        return getattr(importlib.import_module(self.module), self.attribute)


def lookup(mapping: Mapping[str, Value], name: str, kind: str, also: Iterable[str] = (), hint: str = "") -> Value:
    """``mapping[name]``, or a UserError: "Unknown <kind> '<name>'; choose one of: a, b, c<hint>."

    ``also``: choices the caller handles before the lookup (e.g. ``auto``), listed first.
    """
    if name not in mapping:
        raise UserError(f"Unknown {kind} '{name}'; choose one of: {', '.join([*also, *mapping])}{hint}.")
    return mapping[name]


def spelled_out(names: Iterable[str], last: str = "or") -> str:
    """Names for a sentence: ``a, b or c``.

    >>> spelled_out(["sbs", "hsbs", "tab"])
    'sbs, hsbs or tab'
    """
    names = list(names)
    return names[0] if len(names) == 1 else f"{', '.join(names[:-1])} {last} {names[-1]}"
