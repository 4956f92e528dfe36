"""RAFT-Stereo (Lipson, Teed, Deng, 3DV 2021) predicting signed disparity ``d = x_L - x_R``.

Range-free: the estimate starts at 0 and GRU updates move it either way; the correlation
lookup follows it to either side (``correlation``). Final disparity is upsampled from
1/2**n_downsample by RAFT's learned convex combination of 3x3 neighbours.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from comfortkit.neural import require_torch
from comfortkit.neural.config import ModelConfig
from comfortkit.neural.correlation import CorrelationPyramid1D
from comfortkit.neural.device import autocast
from comfortkit.neural.encoders import ContextEncoder, FeatureEncoder
from comfortkit.neural.update import MultiUpdateBlock

if TYPE_CHECKING:
    import torch  # torch's own types; at run time require_torch, whose UserError says how to install it
else:
    torch = require_torch()
nn = torch.nn
F = torch.nn.functional


class RaftStereo(nn.Module):
    def __init__(self, config: ModelConfig):
        super().__init__()
        self.config = config
        c = config
        self.fnet = FeatureEncoder(c.encoder_dims, c.feature_dim, c.feature_norm, c.n_downsample)
        self.cnet = ContextEncoder(c.encoder_dims, c.hidden_dim, c.context_norm, c.n_downsample)
        self.context_zqr_convs = nn.ModuleList(
            nn.Conv2d(c.hidden_dim, 3 * c.hidden_dim, 3, padding=1) for _ in range(3)
        )
        self.update_block = MultiUpdateBlock(c)
        self.train()

    def train(self, mode: bool = True) -> RaftStereo:
        """Training mode with BatchNorm statistics frozen, as RAFT-Stereo trains."""
        super().train(mode)
        for module in self.modules():
            if isinstance(module, nn.BatchNorm2d):
                module.eval()
        return self

    def forward(
        self, left: torch.Tensor, right: torch.Tensor, iterations: int = 12, all_iterations: bool = False
    ) -> torch.Tensor | list[torch.Tensor]:
        """Disparity (B,1,H,W) px from RGB float tensors 0..255 (B,3,H,W), sides multiples of size_divisor.

        ``all_iterations``: the list of every iteration's estimate (for the sequence loss).
        """
        left = 2 * (left / 255.0) - 1
        right = 2 * (right / 255.0) - 1
        with autocast(left.device):
            levels = self.cnet(left)
            net = [torch.tanh(hidden) for hidden, _ in levels]
            context = [conv(torch.relu(ctx)).chunk(3, dim=1) for (_, ctx), conv in zip(levels, self.context_zqr_convs)]
            left_features, right_features = self.fnet(torch.cat([left, right])).chunk(2)
        corr = CorrelationPyramid1D(left_features, right_features, self.config.corr_levels, self.config.corr_radius)
        disparity = torch.zeros_like(net[0][:, :1], dtype=torch.float32)
        estimates = []
        for i in range(iterations):
            disparity = disparity.detach()
            flow = torch.cat([-disparity, torch.zeros_like(disparity)], dim=1)
            with autocast(left.device):
                net, mask, delta = self.update_block(net, context, corr(disparity), flow)
            disparity = disparity - delta[:, :1].float()
            if all_iterations or i == iterations - 1:
                estimates.append(self.upsample(disparity, mask.float()))
        return estimates if all_iterations else estimates[-1]

    def upsample(self, disparity: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Disparity (B,1,h,w) at feature resolution to (B,1,f·h,f·w) px: softmax-weighted 3x3 neighbours."""
        factor = self.config.downsample_factor
        batch, _, height, width = disparity.shape
        weights = torch.softmax(mask.view(batch, 1, 9, factor, factor, height, width), dim=2)
        neighbours = F.unfold(factor * disparity, 3, padding=1).view(batch, 1, 9, 1, 1, height, width)
        up = (weights * neighbours).sum(dim=2)
        return up.permute(0, 1, 4, 2, 5, 3).reshape(batch, 1, factor * height, factor * width)
