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


def right_view_x(disparity_px: np.ndarray) -> np.ndarray:
    """Where each left pixel's match lies in the right view: ``x_R = x - d`` (px, float64; NaN where d is NaN)."""
    return np.arange(disparity_px.shape[1])[None, :] - disparity_px


def lands_in_right_view(disparity_px: np.ndarray) -> np.ndarray:
    """Left pixels whose match ``x - d`` lies inside the right view, 0 <= x - d <= W - 1 (bool HxW; False where d is
    NaN).
    """
    with np.errstate(invalid="ignore"):
        x_right = right_view_x(disparity_px)
        return (x_right >= 0) & (x_right <= disparity_px.shape[1] - 1)


def right_view_columns(disparity_px: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The whole right-view column ``rint(x - d)`` of each left pixel's match (int64; 0 where d is NaN) and
    whether it lies in the right view (bool; False where d is NaN): for forward-warping a disparity map."""
    known = np.isfinite(disparity_px)
    columns = np.rint(right_view_x(np.where(known, disparity_px, 0))).astype(np.int64)
    return columns, known & (columns >= 0) & (columns < disparity_px.shape[1])
