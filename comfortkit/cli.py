"""The `comfort` command: a thin typer app that registers the subcommands and turns errors into one sentence."""

from __future__ import annotations

import logging
import os
import signal
import sys
import warnings

import typer
from rich.markup import escape

from comfortkit import interrupts
from comfortkit.commands.anaglyph import anaglyph
from comfortkit.commands.analyze import analyze
from comfortkit.commands.bench import bench
from comfortkit.commands.listings import budgets, displays, matchers
from comfortkit.commands.recipes import recipes_app
from comfortkit.commands.reposition import reposition
from comfortkit.commands.train import train
from comfortkit.console import console, print_error
from comfortkit.errors import UserError, environment_error

INTERRUPTED = 130
TERMINATED = 128 + signal.SIGTERM
"""Exit status after SIGTERM, handled as Ctrl-C is (outputs cleaned up the same way)."""

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help=(
        "Measure and fix the viewing comfort of stereoscopic 3D video. "
        "Disparity d = x_L - x_R (+ in front of the screen), in %W of the per-eye width."
    ),
)
app.command("analyze")(analyze)
app.command("reposition")(reposition)
app.add_typer(recipes_app, name="recipes")
app.command("anaglyph")(anaglyph)
app.command("bench")(bench)
app.command("displays")(displays)
app.command("budgets")(budgets)
app.command("matchers")(matchers)
app.command("train")(train)


def quiet_libraries() -> None:
    """Keep library chatter off stderr, which carries our progress, warnings and errors only.

    OpenCV's "[ WARN:0@…]" lines (read before cv2 is imported), matplotlib's log ("building the font
    cache") and its Python warnings; x265's banner is switched off where the encoder is opened (io/writer.py).
    """
    os.environ.setdefault("OPENCV_LOG_LEVEL", "ERROR")
    logging.getLogger("matplotlib").setLevel(logging.ERROR)
    warnings.filterwarnings("ignore", module=r"matplotlib(\.|$)")


def main() -> None:
    """Entry point: runs the app; bad input prints one sentence and exits with status 2."""
    quiet_libraries()
    command = typer.main.get_command(app)
    stops = [signal.SIGTERM]
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not where the shell ignores it
        stops.append(signal.SIGINT)
    for signum in stops:
        signal.signal(signum, interrupts.interrupt)
    sys.unraisablehook = interrupts.unraisable_hook
    try:
        try:
            status = command.main(prog_name="comfort", standalone_mode=False)
        finally:  # the command has ended: a stop request from here on only sets the exit status
            for signum in stops:
                signal.signal(signum, interrupts.record)
    except UserError as error:
        print_error(str(error))
        sys.exit(2)
    except typer.TyperException as error:  # typer's own click: usage mistakes (exit 2) with the usage line
        if hasattr(error, "show"):
            error.show()
        else:
            print_error(error.format_message())
        sys.exit(error.exit_code)
    except (typer.Abort, KeyboardInterrupt):
        status = INTERRUPTED
    except Exception as error:
        if isinstance(error, OSError) and (sentence := environment_error(error)) is not None:
            print_error(str(sentence))  # a full disk or a read-only folder is the environment, not a bug
            sys.exit(2)
        if os.environ.get("COMFORTKIT_DEBUG"):  # a bug: still one sentence, the traceback on request
            raise
        console.print(
            f"[bold red]internal error:[/] {type(error).__name__}: {escape(str(error))} "
            "(set COMFORTKIT_DEBUG=1 for the traceback, and please report it)",
            highlight=False,
        )
        sys.exit(1)
    # Without standalone mode, typer returns the status of typer.Exit, and 130 for Ctrl-C. A stop request whose
    # KeyboardInterrupt was swallowed (interrupts.py) still ends the command with the signal's status.
    if (signum := interrupts.consume()) is not None:
        status = 128 + signum
    if status in (INTERRUPTED, TERMINATED):
        console.print("interrupted: finished outputs and cached frames were kept, nothing half-written was left behind")
    if isinstance(status, int) and status:
        sys.exit(status)
