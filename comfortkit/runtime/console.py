"""Shared terminal output: stderr for progress and messages, stdout for listings, and the progress bar style."""

from __future__ import annotations

import sys

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

console = Console(stderr=True)
"""Progress, warnings and errors."""
listing = Console(width=None if sys.stdout.isatty() else 160)
"""What a user asked to see (catalogues, recipes) goes to stdout; a pipe gets wide lines, not wrapped cells."""
PROGRESS_REFRESH_HZ = 4
"""Redraws of a progress bar a second: rich's 10 cost its drawing thread about 1 % of a core beside a film's
analysis, for a bar whose count and ETA change by the second."""


def progress_bar() -> Progress:
    """A bar with count, elapsed time and ETA, drawn on stderr."""
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("•"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        refresh_per_second=PROGRESS_REFRESH_HZ,
    )


def print_error(message: str) -> None:
    """One error sentence on stderr, its text shown as is (no rich markup)."""
    console.print(f"[bold red]error:[/] {escape(message)}", highlight=False)
