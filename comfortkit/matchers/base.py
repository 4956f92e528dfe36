"""The matcher protocol every signed matcher implements."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from comfortkit.disparity import Disparity, SearchRange


class Matcher(Protocol):
    """Estimates signed disparity of a rectified pair.

    ``left``/``right``: uint8 RGB arrays HxWx3 of equal shape. ``search``: the signed range the
    content may span, in px at width W (a matcher without a range may use it only for validity).
    Returns disparity in px at width W with a validity mask.
    """

    name: str

    def match(self, left: np.ndarray, right: np.ndarray, search: SearchRange) -> Disparity: ...
