"""Recipes: shipped ones load, every key is validated by name, unknown keys are errors; `comfort recipes`."""

import math
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from comfortkit.cli.recipes import recipes_app
from comfortkit.errors import UserError
from comfortkit.repositioning.recipe import SCHEMA, load_recipe, parse_recipe, shipped_recipe_names
from comfortkit.repositioning.run import encode_settings

SHIPPED = sorted(path.stem for path in (Path(__file__).resolve().parents[1] / "recipes").glob("*.toml"))
"""The checkout's recipes/*.toml: a new recipe is tested without editing this file."""


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_recipe_loads_with_sane_limits_and_settings(name):
    recipe = load_recipe(name)
    assert recipe.name == name and recipe["description"]
    limits = recipe.limits
    assert 0 <= limits.front_max_pct and 0 < limits.behind_max_pct <= recipe.display.divergence_pct + 1e-9
    assert recipe.trajectory_settings().behind_max_pct == limits.behind_max_pct
    assert encode_settings(recipe).codec == recipe["render.codec"]


def test_shipped_recipes_are_found_and_keep_their_intent():
    assert shipped_recipe_names() == SHIPPED
    sky = load_recipe("tv-sky")
    assert (sky.limits.front_max_pct, sky.limits.behind_max_pct, sky.limits.total_max_pct) == (1.0, 2.0, 3.0)
    assert sky.display.name == "tv-65"
    cinema = load_recipe("cinema")
    assert cinema.limits.rule == "one-degree" and cinema.limits.behind_max_pct == pytest.approx(0.5)
    assert cinema.limits.behind_max_pct < load_recipe("one-degree").limits.behind_max_pct
    assert load_recipe("behind-screen").trajectory_settings().front_limit_pct == 0.0
    assert load_recipe("behind-screen")["render.floating_window"] is True
    pop = load_recipe("pop-out")
    assert pop["placement.goal"] == "percentile" and pop["placement.percentile"] == 5


def test_recipe_by_path_and_defaults(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text('[budget]\nrule = "one-degree"\nfront_max_pct = 0.8\n[display]\npreset = "monitor-27"\n')
    recipe = load_recipe(path)
    assert recipe.name == "mine" and recipe.limits.front_max_pct == pytest.approx(0.8)
    assert recipe["render.codec"] == "libx264" and recipe["trajectory.smooth_weights"] == [10.0, 1.0, 100.0]
    # a looser limit than the rule's is refused, naming the key (README: never looser)
    for key in ("front_max_pct", "behind_max_pct"):
        with pytest.raises(UserError, match=f"budget.{key}.*looser than the sky rule"):
            parse_recipe(f'[budget]\nrule = "sky"\n{key} = 5.0\n', "loose", "test")


@pytest.mark.parametrize(
    "text, key",
    [
        ('colour = "red"\n', "colour"),
        ('[render]\nedges = "black"\n', "render.edges"),
        ('[placement]\ngoal = "middle"\n', "placement.goal"),
        ("[placement]\npercentile = 42\n", "placement.percentile"),
        ("[trajectory]\nmax_speed_pct_per_s = -1.0\n", "trajectory.max_speed_pct_per_s"),
        ("[trajectory]\nsmooth_weights = [1, 2]\n", "trajectory.smooth_weights"),
        ("[trajectory]\nease_in_frames = 2.5\n", "trajectory.ease_in_frames"),
        ("[render]\nfloating_window = 1\n", "render.floating_window"),
        ("[render]\ncrf = true\n", "render.crf"),
        ('[display]\npreset = "imax"\n', "display.preset"),
        ('[budget]\nrule = "gentle"\n', "budget.rule"),
    ],
)
def test_bad_keys_are_errors_naming_the_key(text, key):
    with pytest.raises(UserError, match=key.replace(".", r"\.")):
        parse_recipe(text, "bad", "test")


def test_unknown_section_and_bad_toml_are_errors():
    with pytest.raises(UserError, match=r"\[optimiser\]"):
        parse_recipe("[optimiser]\nx = 1\n", "bad", "test")
    with pytest.raises(UserError, match="not valid TOML"):
        parse_recipe("[render\n", "bad", "test")
    with pytest.raises(UserError, match="Unknown recipe 'nope'"):
        load_recipe("nope")


def test_schema_documents_every_key():
    for keys in SCHEMA.values():
        for spec in keys.values():
            assert spec.help and (
                spec.default is None or not isinstance(spec.default, float) or math.isfinite(spec.default)
            )


def test_recipes_command_lists_and_shows(monkeypatch):
    from comfortkit.runtime.console import listing

    monkeypatch.setattr(listing, "width", 200)  # the listings' console (stdout): no wrapping of the table cells
    app = typer.Typer()
    app.add_typer(recipes_app, name="recipes")
    runner = CliRunner()
    listed = runner.invoke(app, ["recipes"])
    assert listed.exit_code == 0, listed.output
    assert all(name in listed.output for name in SHIPPED)
    again = runner.invoke(app, ["recipes", "list"])
    assert again.exit_code == 0 and "pop-out" in again.output
    shown = runner.invoke(app, ["recipes", "show", "cinema"])
    assert shown.exit_code == 0, shown.output
    assert "budget.behind_max_pct" in shown.output and "one-degree" in shown.output
    bad = runner.invoke(app, ["recipes", "show", "nope"])
    assert isinstance(bad.exception, UserError)


def test_a_bad_anaglyph_method_is_an_error_naming_the_key_when_the_recipe_is_used():
    # recipe.py imports nothing of render/: the method is checked by reposition.py, before any frame is decoded
    from comfortkit.repositioning.run import anaglyph_method

    recipe = parse_recipe('[render]\nanaglyph = "purple"\n', "bad", "test")
    with pytest.raises(UserError, match=r"render\.anaglyph.*'purple'"):
        anaglyph_method(recipe)
    assert anaglyph_method(recipe, "gray") == "gray"  # --anaglyph overrides the recipe's
    assert anaglyph_method(parse_recipe("", "plain", "test")) == "dubois"
    with pytest.raises(UserError, match="Unknown anaglyph method 'purple'"):
        anaglyph_method(recipe, "purple")
