"""Laying a small picture or a coloured mask over part of a larger one: alpha blending, clipped at the edges."""

from __future__ import annotations

import numpy as np


def blend_at(view: np.ndarray, colour: np.ndarray, alpha: np.ndarray, x0: int, y0: int) -> None:
    """``view`` (H x W x 3, uint8 or uint16) with ``colour`` blended in at ``alpha`` (h x w x 1, 0..1), their top
    left corner at column ``x0``, row ``y0`` (the part outside ``view`` left out), in place. ``colour``: h x w x 3 or
    one RGB colour, in the view's levels."""
    h, w = alpha.shape[:2]
    a0, b0 = max(0, -y0), max(0, -x0)
    a1, b1 = min(h, view.shape[0] - y0), min(w, view.shape[1] - x0)
    if a1 <= a0 or b1 <= b0:
        return
    region = view[y0 + a0 : y0 + a1, x0 + b0 : x0 + b1]
    weight = alpha[a0:a1, b0:b1]
    ink = colour[a0:a1, b0:b1] if colour.ndim == 3 else colour
    peak = 65535.0 if view.dtype == np.uint16 else 255.0
    blended = region.astype(np.float32) * (1 - weight) + ink * weight
    region[...] = np.clip(blended + 0.5, 0, peak).astype(view.dtype)
