"""Recipes: a display, a comfort budget, a placement goal, optimiser, render settings and eye corrections, in one TOML
file.

Shipped recipes live in ``recipes/*.toml`` (installed as ``comfortkit/recipes`` package data, found
beside the package in a checkout). Every key is checked against :data:`SCHEMA`: a wrong
type, a value out of range or an unknown key is a UserError that names the key.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Container
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from comfortkit.choices import lookup
from comfortkit.comfort import BUDGET_RULES, BudgetLimits, budget_limits
from comfortkit.display import DISPLAY_PRESETS, Display, display_from_options
from comfortkit.errors import UserError
from comfortkit.qc.limits import MEANINGS, QCLimits
from comfortkit.repositioning.zdp import EDGE_MODES, GOALS, TrajectorySettings

if TYPE_CHECKING:
    from importlib.abc import Traversable

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

PERCENTILE_COLUMNS = (1, 5, 50, 95, 99)
"""Percentiles the analysis keeps per frame (``disp_p<N>_pct``): the ones a placement goal may use."""


@dataclass(frozen=True)
class Key:
    """One recipe key: its type, default (None = optional), a check and what it means."""

    kind: type | tuple[type, ...]
    default: Any
    help: str
    check: Callable[[Any], bool] = lambda value: True
    expect: str = ""


def _positive(value: float) -> bool:
    return math.isfinite(value) and value > 0


def _non_negative(value: float) -> bool:
    return math.isfinite(value) and value >= 0


def _one_of(choices: Container[object]) -> Callable[[Any], bool]:
    return lambda value: value in choices


SCHEMA: dict[str, dict[str, Key]] = {
    "": {
        "description": Key(str, "", "One line saying what the recipe is for."),
    },
    "display": {
        "preset": Key(
            str,
            "tv-65",
            "Display preset (see `comfort displays`).",
            _one_of(DISPLAY_PRESETS),
            f"one of {', '.join(DISPLAY_PRESETS)}",
        ),
        "screen_width_m": Key(
            float, None, "Screen width in metres (overrides the preset).", _positive, "a positive number"
        ),
        "viewing_distance_m": Key(
            float, None, "Viewing distance in metres (overrides the preset).", _positive, "a positive number"
        ),
        "eye_separation_m": Key(
            float,
            None,
            "Eye separation in metres (overrides the preset; default 0.063).",
            _positive,
            "a positive number",
        ),
    },
    "budget": {
        "rule": Key(
            str,
            "sky",
            "Comfort budget rule (see `comfort budgets`); divergence always applies.",
            _one_of(BUDGET_RULES),
            f"one of {', '.join(BUDGET_RULES)}",
        ),
        "front_max_pct": Key(
            float, None, "Tighter front limit in %W than the rule's (never looser).", _non_negative, "a number >= 0"
        ),
        "behind_max_pct": Key(
            float, None, "Tighter behind limit in %W than the rule's (never looser).", _non_negative, "a number >= 0"
        ),
        "margin_pct": Key(
            float,
            0.1,
            "Keep frames this far (%W) inside the limits where their range leaves room.",
            _non_negative,
            "a number >= 0",
        ),
        **{
            name: Key(float, getattr(QCLimits(), name), f"QC: {MEANINGS[name]}", _positive, "a positive number")
            for name in QCLimits.names()
        },
    },
    "placement": {
        "goal": Key(
            str,
            "fit",
            "fit: least shift that fits the budget; median: the median on the screen plane; "
            "percentile: that percentile on the screen plane; behind: nothing in front, least shift.",
            _one_of(GOALS),
            f"one of {', '.join(GOALS)}",
        ),
        "percentile": Key(
            int,
            50,
            "Percentile put on the screen plane by goal = percentile.",
            _one_of(PERCENTILE_COLUMNS),
            f"one of {', '.join(map(str, PERCENTILE_COLUMNS))}",
        ),
    },
    "trajectory": {
        "max_speed_pct_per_s": Key(
            float, 1.0, "Fastest change of the shift within a shot, %W per second.", _positive, "a positive number"
        ),
        "max_cut_jump_pct": Key(
            float,
            1.0,
            "Largest change of the median disparity at a cut, %W (soft: the budget wins).",
            _non_negative,
            "a number >= 0",
        ),
        "ease_in_frames": Key(
            int,
            0,
            "Frames over which the placement goal fades in after a cut.",
            lambda value: value >= 0,
            "an integer >= 0",
        ),
        "smooth_weights": Key(
            list,
            [10.0, 1.0, 100.0],
            "L1 weights of the 1st, 2nd and 3rd differences of the shift (Grundmann et al. 2011).",
            lambda value: (
                len(value) == 3
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) and v >= 0 for v in value)
            ),
            "three numbers >= 0",
        ),
    },
    "render": {
        "edge": Key(
            str,
            "black",
            "black: leave the shifted-out bands black (a floating window); crop: zoom both eyes "
            "just past them (scales disparities by N/(N-c), accounted for).",
            _one_of(EDGE_MODES),
            f"one of {', '.join(EDGE_MODES)}",
        ),
        "floating_window": Key(bool, False, "Mask the edges of shots whose in-front content touches the frame edge."),
        "anaglyph": Key(
            str,
            "dubois",
            "Anaglyph method of the .anaglyph.mp4 output (`comfort anaglyph --help`); checked when the recipe is used.",
        ),
        "codec": Key(str, "libx264", "Video encoder of both outputs."),
        "crf": Key(
            int,
            18,
            "Constant rate factor (lower = better quality, larger files).",
            lambda value: 0 <= value <= 63,
            "an integer from 0 to 63",
        ),
        "preset": Key(str, "medium", "Encoder speed preset (x264/x265 names: ultrafast ... veryslow)."),
    },
    "correct": {  # repositioning/corrections.py; off by default: a reposition changes only the depth unless asked
        "vertical": Key(
            bool, False, "Remove the right eye's vertical offset (QC vertical_px), per shot, in the HIT's warp."
        ),
        "roll": Key(
            bool,
            False,
            "Remove the right eye's roll about the frame centre (QC roll_deg), per shot, in the HIT's warp.",
        ),
        "scale": Key(bool, False, "Remove the right eye's magnification (QC scale_pct), per shot, in the HIT's warp."),
        "colour": Key(
            bool,
            False,
            "Match the right eye's colour to the left per shot: gain and offset per channel in linear "
            "light, fitted on matched pixels.",
        ),
        "swap": Key(bool, False, "Swap back the eyes of shots the QC finds swapped (eyes_swapped)."),
        "delay": Key(
            bool,
            False,
            "Delay the early eye by the QC's eye delay in whole frames (the shot's first frame is repeated; reported).",
        ),
    },
}


@dataclass(frozen=True)
class Recipe:
    """A validated recipe; ``values[section][key]`` holds every key, defaults filled in."""

    name: str
    source: str
    values: dict[str, dict[str, Any]]

    def __getitem__(self, dotted: str) -> Any:
        section, _, key = dotted.rpartition(".")
        return self.values[section][key]

    @property
    def display(self) -> Display:
        return display_from_options(
            self["display.preset"],
            self["display.screen_width_m"],
            self["display.viewing_distance_m"],
            self["display.eye_separation_m"],
        )

    @property
    def limits(self) -> BudgetLimits:
        """The rule's limits on the display (divergence included), tightened by the recipe's own."""
        rule = budget_limits(self["budget.rule"], self.display)
        front, behind = self["budget.front_max_pct"], self["budget.behind_max_pct"]
        return rule.tightened_by(
            BudgetLimits(rule.rule, math.inf if front is None else front, math.inf if behind is None else behind)
        )

    @property
    def qc_limits(self) -> QCLimits:
        """The between-the-eyes QC limits (``budget.vertical_max_px`` …)."""
        return QCLimits().overridden({name: self[f"budget.{name}"] for name in QCLimits.names()})

    def trajectory_settings(self) -> TrajectorySettings:
        limits = self.limits
        first, second, third = (float(v) for v in self["trajectory.smooth_weights"])  # three: the schema's check
        return TrajectorySettings(
            limits.front_max_pct,
            limits.behind_max_pct,
            limits.total_max_pct,
            margin_pct=self["budget.margin_pct"],
            goal=self["placement.goal"],
            max_speed_pct_per_s=self["trajectory.max_speed_pct_per_s"],
            max_cut_jump_pct=self["trajectory.max_cut_jump_pct"],
            ease_in_frames=self["trajectory.ease_in_frames"],
            smooth_weights=(first, second, third),
            edge=self["render.edge"],
        )


def recipes_folder() -> Traversable:
    """The shipped recipes: ``comfortkit/recipes`` package data in a wheel, else ``recipes/`` of the checkout."""
    packaged = resources.files("comfortkit") / "recipes"
    return packaged if packaged.is_dir() else Path(__file__).resolve().parents[2] / "recipes"


def shipped_recipes() -> dict[str, Traversable]:
    """The shipped recipes by name (the file's stem), in name order: every ``*.toml`` of :func:`recipes_folder`."""
    entries = (entry for entry in recipes_folder().iterdir() if entry.name.endswith(".toml"))
    return dict(sorted((entry.name[: -len(".toml")], entry) for entry in entries))


def shipped_recipe_names() -> list[str]:
    return list(shipped_recipes())


def load_recipe(name_or_path: str | Path) -> Recipe:
    """A shipped recipe by name (``tv-sky``) or a TOML file by path, validated."""
    text = str(name_or_path)
    path = Path(text)
    if path.suffix == ".toml" or path.exists() or "/" in text:
        if not path.is_file():
            raise UserError(f"Recipe file '{path}' does not exist.")
        return parse_recipe(_read_text(path), path.stem, str(path))
    entry = lookup(shipped_recipes(), text, "recipe", hint=", or give a .toml path")
    return parse_recipe(entry.read_text(encoding="utf-8"), text, f"shipped recipe {text}")


def _read_text(path: Path) -> str:
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as error:
        raise UserError(f"Recipe {path} is not UTF-8 text (byte {error.start}); save it as UTF-8 TOML.") from None
    except OSError as error:
        raise UserError(f"Cannot read recipe {path} ({error.strerror or error}).") from None


def parse_recipe(text: str, name: str, source: str) -> Recipe:
    """Validate TOML text against :data:`SCHEMA`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise UserError(f"Recipe {source} is not valid TOML ({error}).") from None
    values: dict[str, dict[str, Any]] = {section: {} for section in SCHEMA}
    for key, value in data.items():
        if isinstance(value, dict):
            if key not in SCHEMA or not key:
                raise UserError(
                    f"Recipe {source}: unknown section [{key}]; sections are "
                    f"{', '.join(f'[{s}]' for s in SCHEMA if s)}."
                )
            for inner, inner_value in value.items():
                values[key][inner] = _checked(source, key, inner, inner_value)
        else:
            values[""][key] = _checked(source, "", key, value)
    for section, keys in SCHEMA.items():
        for key, spec in keys.items():
            values[section].setdefault(key, spec.default)
    recipe = Recipe(name, source, values)
    rule = budget_limits(recipe["budget.rule"], recipe.display)
    for key, limit in (("front_max_pct", rule.front_max_pct), ("behind_max_pct", rule.behind_max_pct)):
        value = values["budget"][key]
        if value is not None and value > limit:
            raise UserError(
                f"Recipe {source}: 'budget.{key}' = {value} %W is looser than the {rule.rule} rule's {limit:.3f} %W "
                f"on this display; a recipe may only tighten its rule."
            )
    recipe.trajectory_settings()  # the combination must make sense too (display, rule)
    return recipe


def _checked(source: str, section: str, key: str, value: Any) -> Any:
    dotted = f"{section}.{key}" if section else key
    spec = SCHEMA[section].get(key)
    if spec is None:
        raise UserError(
            f"Recipe {source}: unknown key '{dotted}'; keys of {f'[{section}]' if section else 'the top level'} "
            f"are {', '.join(SCHEMA[section])}."
        )
    kinds = (int, float) if spec.kind is float else spec.kind
    if isinstance(value, bool) != (spec.kind is bool) or not isinstance(value, kinds):
        raise UserError(f"Recipe {source}: '{dotted}' must be {_kind_name(spec.kind)}, not {value!r}.")
    if not spec.check(value):
        raise UserError(f"Recipe {source}: '{dotted}' must be {spec.expect}, not {value!r}.")
    return float(cast(float, value)) if spec.kind is float else value  # a number: checked against kinds above


def _kind_name(kind: type | tuple[type, ...]) -> str:
    names: dict[type | tuple[type, ...], str] = {
        str: "a string",
        float: "a number",
        int: "an integer",
        bool: "true or false",
        list: "a list",
    }
    return names[kind]
