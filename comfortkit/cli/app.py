"""The `comfort` command: a thin typer app that registers the subcommands and turns errors into one sentence."""

from __future__ import annotations

import logging
import os
import signal
import sys
import warnings

import typer
from rich.markup import escape

from comfortkit.cli.anaglyph import anaglyph
from comfortkit.cli.analyze import analyze
from comfortkit.cli.bench import bench
from comfortkit.cli.help import Command, Group
from comfortkit.cli.listings import budgets, displays, matchers
from comfortkit.cli.recipes import recipes_app
from comfortkit.cli.reposition import reposition
from comfortkit.cli.subtitles import subtitles
from comfortkit.cli.train import train
from comfortkit.errors import UserError, environment_error
from comfortkit.runtime import interrupts
from comfortkit.runtime.console import console, print_error
from comfortkit.version import package_version

INTERRUPTED = 130
TERMINATED = 128 + signal.SIGTERM
"""Exit status after SIGTERM, handled as Ctrl-C is (outputs cleaned up the same way)."""

app = typer.Typer(
    cls=Group,
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help=(
        "Measure and fix the viewing comfort of stereoscopic 3D video. "
        "Disparity d = x_L - x_R (+ in front of the screen), in %W of the per-eye width."
    ),
)
for name, command in (
    ("analyze", analyze),
    ("reposition", reposition),
    ("subtitles", subtitles),
    ("recipes", recipes_app),
    ("anaglyph", anaglyph),
    ("bench", bench),
    ("displays", displays),
    ("budgets", budgets),
    ("matchers", matchers),
    ("train", train),
):
    if isinstance(command, typer.Typer):
        app.add_typer(command, name=name)
    else:
        app.command(name, cls=Command)(command)


def show_version(value: bool) -> None:
    """`comfort --version`: the installed distribution's version, then exit."""
    if value:
        typer.echo(f"comfort {package_version()}")
        raise typer.Exit()


@app.callback()
def global_options(
    version: bool = typer.Option(
        False, "--version", is_eager=True, callback=show_version, help="Show the version and exit."
    ),
) -> None:
    """Options of `comfort` itself, before the command (typer shows the app's help above, not this)."""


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
    if (stopped_by := interrupts.consume()) is not None:
        status = 128 + stopped_by
    if status in (INTERRUPTED, TERMINATED):
        console.print("interrupted: finished outputs and cached frames were kept, nothing half-written was left behind")
    if isinstance(status, int) and status:
        sys.exit(status)
