"""Signed stereo matchers behind one protocol (base.Matcher), registered by name (registry).

The built-in matchers are imported (and so registered) by ``registry`` when a name is first looked
up, so importing this package stays cheap for ``comfort --help``.
"""

from comfortkit.matchers.registry import accepts, create, describe, names, register

DEFAULT_MATCHER = "c2f"
"""Chosen by measurement with `comfort bench` (README, 'Matchers')."""
DEFAULT_MATCHING_WIDTH_PX = 640
"""Width `comfort analyze`/`reposition` match at: a third of 960 px's SGBM work (cost ~ width³), the
median p1/p99 error on the ground-truth clips still <= 0.05 %W (README, 'Speed')."""

__all__ = ["DEFAULT_MATCHER", "DEFAULT_MATCHING_WIDTH_PX", "create", "describe", "names", "register", "accepts"]
