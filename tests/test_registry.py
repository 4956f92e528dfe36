"""The registries: one lookup error, CLI help built from the mappings, and names readable without heavy libraries."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import typer

from comfortkit.choices import lookup, spelled_out
from comfortkit.cli.app import app
from comfortkit.comfort import BUDGET_RULES, create_rule
from comfortkit.display import DISPLAY_PRESETS, display_from_options
from comfortkit.errors import UserError
from comfortkit.io.layout import LAYOUTS, PACKINGS, layout_by_name
from comfortkit.matchers import MATCHERS, create
from comfortkit.render.anaglyph import anaglyph
from comfortkit.render.anaglyph_methods import METHODS
from comfortkit.repositioning.recipe import load_recipe, shipped_recipes


def option_help(command: str, option: str) -> str:
    """The help text of ``comfort <command> <option>``, as click holds it (no terminal wrapping)."""
    for parameter in typer.main.get_command(app).commands[command].params:
        if option in parameter.opts:
            return parameter.help
    raise AssertionError(f"comfort {command} has no {option}")


def test_lookup_returns_the_entry_or_names_every_choice():
    assert lookup({"a": 1, "b": 2}, "b", "thing") == 2
    with pytest.raises(UserError, match=r"^Unknown thing 'c'; choose one of: auto, a, b, or a path\.$"):
        lookup({"a": 1, "b": 2}, "c", "thing", also=("auto",), hint=", or a path")


def test_names_are_spelled_out_for_a_sentence():
    assert spelled_out(["sky"]) == "sky"
    assert spelled_out(["sbs", "hsbs", "tab"]) == "sbs, hsbs or tab"
    assert spelled_out(["raft", "raft-reposition"], "and") == "raft and raft-reposition"


@pytest.mark.parametrize(
    "kind, mapping, find",
    [
        ("matcher", MATCHERS, create),
        ("budget", BUDGET_RULES, create_rule),
        ("layout", LAYOUTS, layout_by_name),
        ("anaglyph method", METHODS, lambda name: anaglyph(*[np.zeros((2, 2, 3), np.uint8)] * 2, name)),
        ("display", DISPLAY_PRESETS, display_from_options),
        ("recipe", shipped_recipes(), load_recipe),
    ],
)
def test_every_kind_refuses_an_unknown_name_listing_its_mapping(kind, mapping, find):
    with pytest.raises(UserError, match=f"Unknown {kind} 'nonesuch'; choose one of: ") as error:
        find("nonesuch")
    assert all(name in str(error.value) for name in mapping)


@pytest.mark.parametrize(
    "command, option, names",
    [
        ("analyze", "--budget", BUDGET_RULES),
        ("analyze", "--layout", ["auto", *LAYOUTS]),
        ("analyze", "--matcher", MATCHERS),
        ("reposition", "--layout", ["auto", *LAYOUTS]),
        ("reposition", "--matcher", MATCHERS),
        ("reposition", "--out-layout", PACKINGS),
        ("reposition", "--anaglyph", METHODS),
        ("anaglyph", "--method", METHODS),
        ("anaglyph", "--layout", ["auto", *LAYOUTS]),
    ],
)
def test_cli_help_lists_every_registered_choice(command, option, names):
    shown = option_help(command, option)
    assert all(name in shown for name in names), shown


def test_anaglyph_help_describes_every_method():
    shown = option_help("anaglyph", "--method")
    assert all(f"{name}: {method.description}" in shown for name, method in METHODS.items())


def test_registry_names_load_without_numpy_opencv_or_torch():
    """`comfort --help` imports the CLI, which reads every mapping: none may pull in a heavy library."""
    heavy = ("numpy", "cv2", "torch", "scipy", "av", "matplotlib", "PIL", "colour", "scenedetect", "skimage")
    script = f"import sys, comfortkit.cli.app; print(sorted({{m.split('.')[0] for m in sys.modules}} & set({heavy!r})))"
    loaded = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "[]"
