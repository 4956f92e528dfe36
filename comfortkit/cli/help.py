"""How `--help` reads: paragraphs wrapped once, and value labels a user knows (PATH, INTEGER, FILE…).

typer draws help with rich in its "rich" markup mode, which keeps every single line break of a docstring's
second and later paragraphs (and of the first one in the command list): a docstring wrapped at the source's
line length is then wrapped again at the terminal's, leaving half-empty lines. :func:`reflowed` joins each
paragraph onto one line first. typer's own value labels are type names in angle brackets (``<bool>`` even on
flags and ``--help``, ``<list[Path]>``) and its usage line writes arguments as ``{input}`` and ``[inputs]...``:
the :class:`Command` and :class:`Group` classes below label every parameter instead, from an explicit
``metavar=`` where the option has one.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

from typer import _click as click  # typer's own click, whose classes its commands derive from
from typer.core import TyperArgument, TyperCommand, TyperGroup, TyperOption

LABELS = {bool: "BOOLEAN", int: "INTEGER", float: "FLOAT", str: "TEXT", Path: "PATH"}
"""A value's label by its Python type (click's words); a list's is its items'."""


def reflowed(text: str | None) -> str | None:
    """``text`` (a docstring) with each paragraph on one line; paragraphs starting with ``\\b`` are kept as
    written (click's mark for a verbatim block)."""
    if not text:
        return text
    paragraphs = inspect.cleandoc(text).split("\n\n")
    return "\n\n".join(p if p.startswith("\b") else " ".join(p.split("\n")) for p in paragraphs)


def label(annotation: Any) -> str:
    """The label of a value of this type: INTEGER, FLOAT, TEXT, PATH (a list: its items')."""
    items = getattr(annotation, "__args__", None)
    if items and getattr(annotation, "__origin__", None) is list:
        return label(items[0])
    if isinstance(annotation, type) and issubclass(annotation, Path):
        return LABELS[Path]
    return LABELS.get(annotation, getattr(annotation, "__name__", str(annotation)).upper())


class Argument(TyperArgument):
    """A positional argument shown as its label: ``FILE`` (required) or ``[FILE]…`` in the usage line, the
    label in the type column of the help; errors still name it by its parameter name."""

    @property
    def display_name_raw(self) -> str:
        return self.name

    def display_type_rich(self, ctx: click.Context) -> str:
        return self.metavar or ""

    def get_usage_pieces(self, ctx: click.Context) -> list[str]:
        shown = self.display_type_rich(ctx)
        return [shown if self.required else f"[{shown}]"]


def _label_parameters(command: click.Command) -> None:
    """Label every parameter of ``command``: flags get none, other options their metavar or type's label."""
    for param in command.params:
        if isinstance(param, TyperArgument):
            param.__class__ = Argument  # same state, other display
            if param.metavar is None:  # shown instead of typer's "inputs..." in the arguments' panel
                param.metavar = label(param.type_descriptor.annotation) + ("…" if param.nargs != 1 else "")
        elif isinstance(param, TyperOption) and param.metavar is None:
            param.metavar = "" if param.is_flag or param.count else label(param.type_descriptor.annotation)


def _unlabelled_help_option(option: TyperOption | None) -> TyperOption | None:
    """``--help`` is a flag: no value label."""
    if option is not None:
        option.metavar = ""
    return option


class Command(TyperCommand):
    """A command whose help reads well at 80 columns: reflowed docstring, labelled parameters."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.help = reflowed(self.help)
        _label_parameters(self)

    def get_help_option(self, ctx: click.Context) -> TyperOption | None:
        return _unlabelled_help_option(super().get_help_option(ctx))


class Group(TyperGroup):
    """A command group whose help reads well at 80 columns: reflowed help, labelled parameters."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.help = reflowed(self.help)
        _label_parameters(self)

    def get_help_option(self, ctx: click.Context) -> TyperOption | None:
        return _unlabelled_help_option(super().get_help_option(ctx))
