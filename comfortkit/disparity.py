"""The matcher's product: a signed disparity map and where it can be trusted."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Disparity:
    """Signed disparity ``d = x_L - x_R`` in px of the images that were matched (``d > 0`` in front).

    ``px``: float32 HxW, defined on the left view. ``valid``: bool HxW, pixels that passed the
    matcher's consistency check (left-right check or equivalent); statistics use these only.
    """

    px: np.ndarray
    valid: np.ndarray

    def __post_init__(self) -> None:
        if self.px.shape != self.valid.shape:
            raise ValueError(f"disparity {self.px.shape} and validity {self.valid.shape} differ in shape")

    @property
    def width_px(self) -> int:
        return int(self.px.shape[1])


@dataclass(frozen=True)
class SearchRange:
    """Signed disparity hypotheses a matcher must cover, in px of the matched images."""

    min_px: float
    max_px: float

    def __post_init__(self) -> None:
        if not self.min_px < self.max_px:
            raise ValueError(f"empty search range [{self.min_px}, {self.max_px}]")
