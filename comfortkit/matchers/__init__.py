"""Signed stereo matchers behind one protocol (base.Matcher), registered by name (registry).

The built-in matchers are imported (and so registered) by ``registry`` when a name is first looked
up, so importing this package stays cheap for ``comfort --help``.
"""

from comfortkit.matchers.registry import accepts, create, describe, names, register

DEFAULT_MATCHER = "c2f"
"""Chosen by measurement with `comfort bench` (README, 'Matchers')."""

__all__ = ["DEFAULT_MATCHER", "create", "describe", "names", "register", "accepts"]
