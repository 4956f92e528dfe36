"""Signed stereo matchers behind one protocol (base.Matcher), listed by name in ``registry.MATCHERS``.

A matcher's module is imported when one is built, so importing this package stays cheap for
``comfort --help``.
"""

from comfortkit.matchers.registry import MATCHERS, accepts, check, create, names

DEFAULT_MATCHER = "c2f"
"""Chosen by measurement with `comfort bench` (README, 'Matchers')."""
DEFAULT_MATCHING_WIDTH_PX = 640
"""Width `comfort analyze`/`reposition` match at: a third of 960 px's SGBM work (cost ~ width³), the
median p1/p99 error on the ground-truth clips still <= 0.05 %W (README, 'Speed')."""

__all__ = ["DEFAULT_MATCHER", "DEFAULT_MATCHING_WIDTH_PX", "MATCHERS", "accepts", "check", "create", "names"]
