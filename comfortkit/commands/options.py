"""Options shared by several commands (display, budget), so each is declared once."""

from __future__ import annotations

import typer


DisplayOption = typer.Option("tv-65", "--display", help="Display preset (see `comfort displays`).")
ScreenWidthOption = typer.Option(None, "--screen-width-m", help="Screen width in metres (overrides the preset).")
ViewingDistanceOption = typer.Option(None, "--viewing-distance-m", help="Viewing distance in metres (overrides the preset).")
EyeSeparationOption = typer.Option(None, "--eye-separation-m", help="Eye separation in metres (default 0.063; children >= 0.040).")
BudgetOption = typer.Option("sky", "--budget", help="Comfort budget: sky, one-degree, zone-of-comfort or divergence (see `comfort budgets`).")

