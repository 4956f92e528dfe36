"""Signed stereo matchers behind one protocol (base.Matcher), listed by name in ``registry.MATCHERS``.

A matcher's module is imported when one is built, so importing this package stays cheap for
``comfort --help``.
"""

from comfortkit.matchers.registry import MATCHERS, accepts, check, create, names

DEFAULT_MATCHER = "c2f"
"""Chosen by measurement with `comfort bench` (README, 'Matchers')."""

__all__ = ["DEFAULT_MATCHER", "MATCHERS", "accepts", "check", "create", "names"]
