"""The CLI reads well at 80 columns: `--version`, help wrapped once with labels a user knows and grouped options,
listings that fit the width."""

from __future__ import annotations

import re
import subprocess
from importlib.metadata import version

import pytest
import typer
from conftest import COMFORT
from rich.cells import cell_len
from typer.testing import CliRunner

from comfortkit.cli.app import app
from comfortkit.runtime.console import listing

WIDTH = 80
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")
TYPER_LABEL = re.compile(r"<(?:bool|str|int|float|path|list\[[^\]]*\]|\w+ range)>")
"""typer's own value labels (``<bool>``, ``<list[Path]>``, ``<int range>``); help text may still say ``<stem>``."""
BOX = set("│┃┏┓┗┛┡┩└┘━─╇┳┻┼╭╮╰╯")


def invoke(*args: str, columns: int = WIDTH):
    return CliRunner().invoke(app, list(args), prog_name="comfort", env={"COLUMNS": str(columns)})


def shown(result) -> list[str]:
    """The output's lines, without colour codes or trailing blanks."""
    return [line.rstrip() for line in ANSI.sub("", result.output).splitlines()]


def command_paths(group=None, path=()) -> list[tuple[str, ...]]:
    """Every command and group of `comfort`, as the words that name it (the app itself is ())."""
    group = group or typer.main.get_command(app)
    paths = [path]
    for name, command in group.commands.items():
        if isinstance(command, typer.core.TyperGroup):
            paths += command_paths(command, (*path, name))
        else:
            paths.append((*path, name))
    return paths


COMMANDS = command_paths()


def test_version_is_the_installed_distribution_s():
    result = invoke("--version")
    assert result.exit_code == 0, result.output
    assert result.output == f"comfort {version('comfortkit')}\n"


def test_version_through_the_entry_point_exits_0():
    result = subprocess.run([str(COMFORT), "--version"], capture_output=True, text=True, timeout=60)
    assert (result.returncode, result.stdout, result.stderr) == (0, f"comfort {version('comfortkit')}\n", "")


def test_version_is_an_option_of_the_app_and_a_bare_comfort_still_shows_the_help():
    assert any(re.match(r"│ --version\s+Show the version and exit\.", line) for line in shown(invoke("--help")))
    bare = invoke()
    assert bare.exit_code == 2 and "Usage: comfort [OPTIONS] COMMAND" in bare.output and "analyze" in bare.output


@pytest.mark.parametrize("path", COMMANDS, ids=lambda path: " ".join(path) or "comfort")
def test_help_fits_80_columns_with_labels_a_user_knows(path):
    result = invoke(*path, "--help")
    assert result.exit_code == 0, result.output
    lines = shown(result)
    too_wide = [line for line in lines if cell_len(line) > WIDTH]
    assert not too_wide, "\n".join(too_wide)
    labels = [line for line in lines if TYPER_LABEL.search(line)]
    assert not labels, "\n".join(labels)
    usage = next(line for line in lines if "Usage:" in line)
    assert not re.search(r"\{\w+\}|\[[a-z_]+\]", usage), usage  # arguments as FILE or [PATH…], not {input}
    assert any(re.match(r"│ --help\s+Show this message and exit\.", line) for line in lines)  # no label on a flag


@pytest.mark.parametrize("path", [p for p in COMMANDS if p], ids=" ".join)
def test_help_paragraphs_are_wrapped_once(path):
    """rich keeps a docstring's single line breaks: each paragraph must reach the help on one line, and every line
    of it but its last must be full (the next word would not have fitted)."""
    command = typer.main.get_command(app)
    for name in path:
        command = command.commands[name]
    assert all("\n" not in paragraph for paragraph in command.help.split("\n\n")), command.help
    lines = shown(invoke(*path, "--help"))
    start = next(i for i, line in enumerate(lines) if "Usage:" in line) + 1
    end = next(i for i, line in enumerate(lines) if line.startswith("╭"))
    text = [line.strip() for line in lines[start:end]]
    for line, after in zip(text, text[1:]):
        if line and after:
            assert len(line) + 1 + len(after.split()[0]) > WIDTH - 2, f"wrapped twice: {line!r} / {after!r}"


def test_analyze_help_groups_its_options_into_panels():
    lines = shown(invoke("analyze", "--help"))
    panels = [m.group(1) for line in lines if (m := re.match(r"╭─ (.+?) ─", line))]
    assert panels == ["Arguments", "Options", "Input", "Display and budget", "Analysis", "QC", "Outputs", "Performance"]
    options = [line for line in lines if re.match(r"│ --", line)]
    assert len(options) == len({line.split()[1] for line in options})  # each option shown once
    assert any(re.match(r"│ --qc-limit\s+NAME=VALUE ", line) for line in lines)
    assert any(re.match(r"│ --width,--width-px\s+INTEGER ", line) for line in lines)


@pytest.mark.parametrize(
    "args", [("displays",), ("budgets",), ("matchers",), ("recipes",), ("recipes", "show", "cinema")], ids=" ".join
)
def test_listings_fit_80_columns(args, monkeypatch):
    monkeypatch.setattr(listing, "width", WIDTH)  # an 80-column terminal: nothing may be cut short to fit
    result = invoke(*args)
    assert result.exit_code == 0, result.output
    lines = shown(result)
    too_wide = [line for line in lines if cell_len(line) > WIDTH]
    assert not too_wide, "\n".join(too_wide)
    assert "…" not in result.output, result.output
    monkeypatch.setattr(listing, "width", 200)  # a pipe (a wide console): the tables keep within 80 columns
    wide = [line for line in shown(invoke(*args)) if BOX & set(line) and cell_len(line) > WIDTH]
    assert not wide, "\n".join(wide)


def test_the_analysis_progress_names_what_it_counts(monkeypatch, tmp_path):
    import comfortkit.analysis.run
    from comfortkit.cli.common import analyze_with_progress

    class Bar:
        def add_task(self, description, total):
            self.description = description
            return 0

        def update(self, task, completed, total):
            self.counts = (completed, total)

    def run(input, settings, on_frame, source, decode_pass):
        on_frame(144, 144)  # called per decoded frame, matched or not

    monkeypatch.setattr(comfortkit.analysis.run, "analyze", run)
    bar = Bar()
    analyze_with_progress(tmp_path / "film.mp4", None, bar)
    assert bar.description == "decoding frames" and bar.counts == (144, 144)
