"""The matchers by name: ``MATCHERS`` lists each one's class and description; ``create(name)`` builds one.

A matcher's module is imported only when it is built (start-up speed: they import OpenCV, raft
builds torch), so listing and checking names stays cheap for ``comfort --help``. A new matcher is
one file with a class that has ``match`` (``base.Matcher``) and one line here.
"""

from __future__ import annotations

import inspect
from typing import TYPE_CHECKING, Any

from comfortkit.choices import Plugin, lookup

if TYPE_CHECKING:
    from comfortkit.matchers.base import Matcher

MATCHERS: dict[str, Plugin] = {
    "c2f": Plugin(
        "comfortkit.matchers.coarse_to_fine",
        "CoarseToFineMatcher",
        "Coarse-to-fine signed SGBM: whole range at 1/4 size, then full size over the scene's own range",
    ),
    "dis": Plugin(
        "comfortkit.matchers.dis",
        "DisMatcher",
        "DIS optical flow, horizontal component as signed disparity; range-free, forward-backward checked",
    ),
    "onesided": Plugin(
        "comfortkit.matchers.references",
        "OneSidedMatcher",
        "Reference, not for analysis: SGBM over [0, d_max] only, as released matchers search",
    ),
    "raft": Plugin(
        "comfortkit.matchers.raft",
        "RaftMatcher",
        "RAFT-Stereo (range-free, signed), weights from --weights PATH; left-right checked",
    ),
    "raft-reposition": Plugin(
        "comfortkit.matchers.raft",
        "RaftRepositionMatcher",
        "RAFT-Stereo on the pair re-positioned by a fixed budget (default 2.9 %W), budget subtracted",
    ),
    "reposition": Plugin(
        "comfortkit.matchers.references",
        "RepositionMatcher",
        "Reference, not for analysis: shift by a fixed 2.9 %W, match over [0, d_max], subtract",
    ),
    "sgbm": Plugin(
        "comfortkit.matchers.sgbm",
        "SgbmMatcher",
        "OpenCV StereoSGBM (3-way) over the whole signed range given, edges padded",
    ),
}


def names() -> list[str]:
    return list(MATCHERS)


def check(name: str) -> str:
    """``name`` if a matcher is registered under it, else a UserError listing the matchers."""
    lookup(MATCHERS, name, "matcher")
    return name


def accepts(name: str, option: str) -> bool:
    """Whether the matcher registered as ``name`` takes the keyword option ``option``."""
    parameters = inspect.signature(lookup(MATCHERS, name, "matcher").load()).parameters
    return option in parameters or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values())


def create(name: str, **options: Any) -> Matcher:
    """Build the matcher registered as ``name`` with its options."""
    return lookup(MATCHERS, name, "matcher").load()(**options)
