"""The `comfort` command: a thin typer app that registers the subcommands and turns errors into one sentence."""

from __future__ import annotations

import os
import signal
import sys

import click
import typer
from rich.markup import escape

from comfortkit.commands.anaglyph import anaglyph
from comfortkit.commands.analyze import analyze
from comfortkit.commands.bench import bench
from comfortkit.commands.listings import budgets, displays, matchers
from comfortkit.commands.recipes import recipes_app
from comfortkit.commands.reposition import reposition
from comfortkit.commands.train import train
from comfortkit.console import console, print_error
from comfortkit.errors import UserError

INTERRUPTED = 130
TERMINATED = 128 + signal.SIGTERM
"""Exit status after SIGTERM, handled as Ctrl-C is (outputs cleaned up the same way)."""

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Measure and fix the viewing comfort of stereoscopic 3D video. Disparity d = x_L - x_R (+ in front of the screen), in %W of the per-eye width.")
app.command("analyze")(analyze)
app.command("reposition")(reposition)
app.add_typer(recipes_app, name="recipes")
app.command("anaglyph")(anaglyph)
app.command("bench")(bench)
app.command("displays")(displays)
app.command("budgets")(budgets)
app.command("matchers")(matchers)
app.command("train")(train)


def main() -> None:
    """Entry point: runs the app; bad input prints one sentence and exits with status 2."""
    command = typer.main.get_command(app)
    terminated = []

    def on_sigterm(signum, frame):
        terminated.append(signum)
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_sigterm)
    try:
        status = command.main(prog_name="comfort", standalone_mode=False)
    except UserError as error:
        print_error(str(error))
        sys.exit(2)
    except click.ClickException as error:
        error.show()
        sys.exit(error.exit_code)
    except (click.exceptions.Abort, KeyboardInterrupt):
        status = INTERRUPTED
    except Exception as error:  # a bug: still one sentence, the traceback on request
        if os.environ.get("COMFORTKIT_DEBUG"):
            raise
        console.print(f"[bold red]internal error:[/] {type(error).__name__}: {escape(str(error))} (set COMFORTKIT_DEBUG=1 for the traceback, and please report it)", highlight=False)
        sys.exit(1)
    # Without standalone mode, typer returns the status of typer.Exit, and 130 for Ctrl-C.
    if status == INTERRUPTED:
        console.print("interrupted: finished outputs and cached frames were kept, nothing half-written was left behind")
        status = TERMINATED if terminated else status
    if isinstance(status, int) and status:
        sys.exit(status)
