"""The 1-D all-pairs correlation pyramid along each row, looked up at signed disparities.

Nothing bounds the hypotheses to ``[0, d_max]``: the lookup is centred on the current
estimate ``x_R = x_L - d`` whatever its sign, and reads zero outside the right view.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from comfortkit.neural import require_torch

if TYPE_CHECKING:
    import torch  # torch's own types; at run time require_torch, whose UserError says how to install it
else:
    torch = require_torch()
F = torch.nn.functional


class CorrelationPyramid1D:
    """Dot products of every left feature with every right feature of the same row, / sqrt(C).

    Level ``i`` averages pairs of right-view columns ``i`` times (RAFT-Stereo's ``CorrBlock1D``),
    so a lookup of radius r at level i spans ±r·2**i feature columns.
    """

    def __init__(self, left_features: torch.Tensor, right_features: torch.Tensor, levels: int, radius: int):
        batch, channels, height, width = left_features.shape
        volume = torch.einsum("bchx,bchy->bhxy", left_features.float(), right_features.float()) / channels**0.5
        volume = volume.reshape(batch * height * width, 1, width)
        self.pyramid = [volume]
        for _ in range(levels - 1):
            volume = F.avg_pool1d(volume, 2, stride=2)
            self.pyramid.append(volume)
        self.radius = radius
        self.shape = (batch, height, width)

    def __call__(self, disparity: torch.Tensor) -> torch.Tensor:
        """Correlations around ``x_L - d`` for disparity (B,1,H,W) in feature px: (B, levels·(2r+1), H, W)."""
        batch, height, width = self.shape
        columns = torch.arange(width, device=disparity.device, dtype=torch.float32).view(1, 1, 1, width)
        target = (columns - disparity.float()).reshape(-1, 1)
        offsets = torch.arange(-self.radius, self.radius + 1, device=disparity.device, dtype=torch.float32)
        samples = [
            _sample_linear(volume[:, 0], target / 2**level + offsets) for level, volume in enumerate(self.pyramid)
        ]
        return torch.cat(samples, dim=1).view(batch, height, width, -1).permute(0, 3, 1, 2).contiguous()


def _sample_linear(rows, x):
    """``rows`` (N, W) read at fractional columns ``x`` (N, K) by linear interpolation, zero outside."""
    width = rows.shape[1]
    left = x.floor()
    weight_right = x - left
    left = left.long()
    result = 0
    for index, weight in ((left, 1 - weight_right), (left + 1, weight_right)):
        inside = (index >= 0) & (index < width)
        result = result + weight * inside * rows.gather(1, index.clamp(0, width - 1))
    return result
