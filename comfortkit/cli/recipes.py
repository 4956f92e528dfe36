"""`comfort recipes`: list the shipped recipes, or show one with every key's value and meaning."""

from __future__ import annotations

import typer
from rich.markup import escape
from rich.table import Table

from comfortkit.cli.help import Command, Group
from comfortkit.cli.listings import LISTING_WIDTH
from comfortkit.runtime.console import listing

recipes_app = typer.Typer(
    cls=Group,
    help="Reposition recipes: display, budget, placement goal, optimiser and render settings.",
    invoke_without_command=True,
    no_args_is_help=False,
)


@recipes_app.callback()
def recipes(context: typer.Context) -> None:
    """List the shipped recipes (the default), or `show NAME` for one."""
    if context.invoked_subcommand is None:
        list_recipes()


@recipes_app.command("list", cls=Command)
def list_recipes() -> None:
    """The shipped recipes with their display, budget and goal."""
    from comfortkit.repositioning.recipe import (  # scipy (the optimiser's settings): only when run
        load_recipe,
        shipped_recipe_names,
    )

    table = Table(title="Recipes (comfort reposition --recipe NAME, or a path to your own .toml)")
    for column in ("name", "display", "budget", "front / behind %W", "goal"):
        table.add_column(column, no_wrap=True)
    descriptions = []
    for name in shipped_recipe_names():
        recipe = load_recipe(name)
        limits = recipe.limits
        goal = recipe["placement.goal"] + (
            f" p{recipe['placement.percentile']}" if recipe["placement.goal"] == "percentile" else ""
        )
        table.add_row(
            name,
            recipe["display.preset"],
            limits.rule,
            f"{limits.front_max_pct:.2f} / {limits.behind_max_pct:.2f}",
            goal,
        )
        descriptions.append(f"[bold]{name}[/]: {recipe['description']}")
    listing.print(table)
    listing.print("\n".join(descriptions))


@recipes_app.command("show", cls=Command)
def show(name: str = typer.Argument(..., metavar="NAME", help="Recipe name or path to a .toml file.")) -> None:
    """Every key of one recipe: its value (defaults filled in) and what it means."""
    from comfortkit.repositioning.recipe import SCHEMA, load_recipe

    recipe = load_recipe(name)
    limits = recipe.limits
    rows = [
        (f"{section}.{key}", repr(recipe.values[section][key]), spec.help)
        for section, keys in SCHEMA.items()
        if section  # the description is the title
        for key, spec in keys.items()
    ]
    key_width = max(len(key) for key, _, _ in rows)
    table = Table(title=f"{recipe.name} ({recipe.source}): {recipe['description']}")
    table.add_column("key", no_wrap=True)
    table.add_column("value, meaning", max_width=LISTING_WIDTH - key_width - 7)  # 7: borders and padding
    for key, value, meaning in rows:
        table.add_row(key, f"{escape(value)}\n[dim]{escape(meaning)}[/]")
    listing.print(table)
    listing.print(
        f"Display: {recipe.display.describe()}; limits ({limits.rule}, divergence included): front "
        f"{limits.front_max_pct:.3f} %W, behind {limits.behind_max_pct:.3f} %W, total {limits.total_max_pct:.3f} %W."
    )
