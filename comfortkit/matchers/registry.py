"""Matchers by name: ``@register("sgbm")`` on a class, ``create("sgbm")`` to build one."""

from __future__ import annotations

import inspect
from typing import TYPE_CHECKING, Callable

from comfortkit.errors import UserError

if TYPE_CHECKING:
    from comfortkit.matchers.base import Matcher

_FACTORIES: dict[str, Callable[..., Matcher]] = {}
_DESCRIPTIONS: dict[str, str] = {}


def register(name: str, description: str):
    """Class decorator that makes a matcher available as ``name``."""

    def decorate(factory):
        _FACTORIES[name] = factory
        _DESCRIPTIONS[name] = description
        factory.name = name
        return factory

    return decorate


def names() -> list[str]:
    _load_builtin_matchers()
    return sorted(_FACTORIES)


def describe(name: str) -> str:
    _load_builtin_matchers()
    return _DESCRIPTIONS[name]


def accepts(name: str, option: str) -> bool:
    """Whether the matcher registered as ``name`` takes the keyword option ``option``."""
    _load_builtin_matchers()
    parameters = inspect.signature(_FACTORIES[name]).parameters
    return option in parameters or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values())


def create(name: str, **options) -> Matcher:
    """Build the matcher registered as ``name`` with its options."""
    _load_builtin_matchers()
    if name not in _FACTORIES:
        raise UserError(f"Unknown matcher '{name}'; choose one of: {', '.join(sorted(_FACTORIES))}.")
    return _FACTORIES[name](**options)


def _load_builtin_matchers() -> None:
    """Built-in matchers register themselves on import; add new ones here (raft imports torch only when built)."""
    from comfortkit.matchers import coarse_to_fine, dis, raft, references, sgbm  # noqa: F401
