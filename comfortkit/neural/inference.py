"""Run a RaftStereo on a uint8 RGB pair: pad to the network's size divisor, predict, crop."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from comfortkit.neural import require_torch
from comfortkit.neural.model import RaftStereo

if TYPE_CHECKING:
    import torch  # torch's own types; at run time require_torch, whose UserError says how to install it
else:
    torch = require_torch()
F = torch.nn.functional


def to_tensor(rgb: np.ndarray, device: torch.device | str) -> torch.Tensor:
    """HxWx3 uint8 (or a BxHxWx3 stack) as float (B,3,H,W) 0..255."""
    batch = rgb[None] if rgb.ndim == 3 else rgb
    return torch.from_numpy(np.ascontiguousarray(batch)).to(device).permute(0, 3, 1, 2).float()


@torch.no_grad()
def predict_disparity(model: RaftStereo, left: np.ndarray, right: np.ndarray, iterations: int = 12) -> np.ndarray:
    """Signed disparity ``d = x_L - x_R`` (float32 HxW, px at the input width) of one pair.

    Sides are padded (edge replicate, right and bottom) to multiples of ``config.size_divisor``.
    """
    model.eval()
    device = next(model.parameters()).device
    height, width = left.shape[:2]
    divisor = model.config.size_divisor
    pad = (0, -width % divisor, 0, -height % divisor)
    views = [F.pad(to_tensor(view, device), pad, mode="replicate") for view in (left, right)]
    disparity = model(*views, iterations=iterations)
    return disparity[0, 0, :height, :width].float().cpu().numpy()
