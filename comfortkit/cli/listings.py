"""`comfort displays`, `comfort budgets`, `comfort matchers`: what can be chosen, with its numbers."""

from __future__ import annotations

import math

from rich.markup import escape
from rich.table import Table

from comfortkit.cli.options import DisplayOption, EyeSeparationOption, ScreenWidthOption, ViewingDistanceOption
from comfortkit.runtime.console import listing

LISTING_WIDTH = 80
"""Every listing's table fits this many columns, in a terminal and in a pipe (whose console is wider)."""


def displays() -> None:
    """Display presets: screen width (m), viewing distance (m), eye separation (m), and what 1° and divergence
    are in %W."""
    from comfortkit.display import DISPLAY_PRESETS, HeadsetDisplay  # numpy: only when the command runs

    table = Table(
        title="Display presets",
        caption="Override any number with --screen-width-m, --viewing-distance-m or --eye-separation-m; "
        "1° %W: one degree in front of the screen.",
    )
    table.add_column("name", no_wrap=True)
    for column in ("width m", "distance m", "eyes m", "1° %W", "divergence %W"):
        table.add_column(column, justify="right")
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
    from comfortkit.display import display_from_options

    target = display_from_options(display, screen_width_m, viewing_distance_m, eye_separation_m)
    title = f"Budgets on {target.describe()}"
    table = Table(title=title, min_width=min(len(title) + 2, LISTING_WIDTH))  # the title on one line
    table.add_column("name", no_wrap=True)
    for column in ("front %W", "behind %W", "total %W"):
        table.add_column(column, justify="right", no_wrap=True)
    show = lambda v: "—" if not math.isfinite(v) else f"{v:.2f}"  # noqa: E731
    for name in BUDGET_RULES:
        limits = budget_limits(name, target)
        table.add_row(name, show(limits.front_max_pct), show(limits.behind_max_pct), show(limits.total_max_pct))
    listing.print(table)
    listing.print("\n".join(f"[bold]{name}[/]: {escape(rule.description)}" for name, rule in BUDGET_RULES.items()))


def matchers() -> None:
    """Registered signed matchers (the default is marked)."""
    from comfortkit.matchers import DEFAULT_MATCHER, MATCHERS

    names = [name + (" (default)" if name == DEFAULT_MATCHER else "") for name in MATCHERS]
    table = Table(title="Matchers (accuracy and speed: README, 'Matchers')")
    table.add_column("name", no_wrap=True)
    table.add_column("description", max_width=LISTING_WIDTH - max(map(len, names)) - 7)  # 7: borders and padding
    for name, entry in zip(names, MATCHERS.values()):
        table.add_row(name, entry.description)
    listing.print(table)
