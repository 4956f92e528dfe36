"""Signed stereo matchers behind one protocol (base.Matcher), registered by name (registry)."""

from comfortkit.matchers.registry import accepts, create, describe, names, register

DEFAULT_MATCHER = "c2f"
"""Chosen by measurement with `comfort bench` (README, 'Matchers')."""
DEFAULT_MATCHING_WIDTH_PX = 640
"""Width `comfort analyze`/`reposition` match at: a third of 960 px's SGBM work (cost ~ width³), the
median p1/p99 error on the ground-truth clips still <= 0.05 %W (README, 'Speed')."""

# Built-in matchers register themselves on import; add new ones here.
from comfortkit.matchers import coarse_to_fine, dis, references, sgbm  # noqa: E402,F401
from comfortkit.matchers import raft  # noqa: E402,F401  (imports torch only when a raft matcher is built)

__all__ = ["DEFAULT_MATCHER", "DEFAULT_MATCHING_WIDTH_PX", "create", "describe", "names", "register", "accepts"]
