"""`comfort displays`, `comfort budgets`, `comfort matchers`: what can be chosen, with its numbers."""

from __future__ import annotations

import math

from rich.table import Table

from comfortkit.commands.options import DisplayOption, EyeSeparationOption, ScreenWidthOption, ViewingDistanceOption
from comfortkit.console import listing


def displays() -> None:
    """Display presets: screen width (m), viewing distance (m), eye separation (m), and what 1° and divergence
    are in %W."""
    from comfortkit.geometry import DISPLAY_PRESETS, HeadsetDisplay  # numpy: only when the command runs

    table = Table(
        title="Display presets (override any number with --screen-width-m, --viewing-distance-m, --eye-separation-m)"
    )
    for column in (
        "name",
        "screen_width_m",
        "viewing_distance_m",
        "eye_separation_m",
        "one_degree_front_pct",
        "divergence_pct",
    ):
        table.add_column(column, justify="right", no_wrap=True)
    for d in DISPLAY_PRESETS.values():
        if isinstance(d, HeadsetDisplay):
            table.add_row(
                d.name,
                "from content",
                f"{d.viewing_distance_m:.2f}",
                f"{d.eye_separation_m:.3f}",
                "degrees",
                "from content",
            )
            continue
        table.add_row(
            d.name,
            f"{d.screen_width_m:.3f}",
            f"{d.viewing_distance_m:.2f}",
            f"{d.eye_separation_m:.3f}",
            f"{float(d.pct_from_parallax_angle_deg(1.0)):.2f}",
            f"{d.divergence_pct:.2f}",
        )
    listing.print(table)


def budgets(
    display: str = DisplayOption,
    screen_width_m: float | None = ScreenWidthOption,
    viewing_distance_m: float | None = ViewingDistanceOption,
    eye_separation_m: float | None = EyeSeparationOption,
) -> None:
    """Comfort budgets and their limits in %W on a display (divergence applied to every rule)."""
    from comfortkit.comfort import BUDGET_RULES, budget_limits
    from comfortkit.geometry import display_from_options

    target = display_from_options(display, screen_width_m, viewing_distance_m, eye_separation_m)
    table = Table(title=f"Budgets on {target.describe()}")
    for column in ("name", "front_max_pct", "behind_max_pct", "total_max_pct"):
        table.add_column(column, no_wrap=True)
    table.add_column("description", overflow="fold")
    show = lambda v: "—" if not math.isfinite(v) else f"{v:.2f}"  # noqa: E731
    for name, rule in BUDGET_RULES.items():
        limits = budget_limits(name, target)
        table.add_row(
            name, show(limits.front_max_pct), show(limits.behind_max_pct), show(limits.total_max_pct), rule.description
        )
    listing.print(table)


def matchers() -> None:
    """Registered signed matchers (the default is marked)."""
    from comfortkit.matchers import DEFAULT_MATCHER, MATCHERS

    table = Table(title="Matchers (accuracy and speed: README, 'Matchers')")
    table.add_column("name", no_wrap=True)
    table.add_column("description", overflow="fold")
    for name, entry in MATCHERS.items():
        table.add_row(name + (" (default)" if name == DEFAULT_MATCHER else ""), entry.description)
    listing.print(table)
