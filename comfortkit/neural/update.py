"""RAFT-Stereo's multi-level ConvGRU update block: motion encoding, three GRUs, disparity and mask heads.

Names follow the original (``core/update.py``) so checkpoints load by name. The head keeps the
original two output channels (optical-flow x, y) so its weights fit; only x is used, and
RAFT-Stereo's flow x is ``x_R - x_L = -d``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from comfortkit.neural import require_torch
from comfortkit.neural.config import ModelConfig

if TYPE_CHECKING:
    import torch  # torch's own types; at run time require_torch, whose UserError says how to install it
else:
    torch = require_torch()
nn = torch.nn
F = torch.nn.functional


class ConvGRU(nn.Module):
    """A 3x3 convolutional GRU whose gates also receive precomputed context biases (cz, cr, cq)."""

    def __init__(self, hidden_dim: int, input_dim: int):
        super().__init__()
        self.convz = nn.Conv2d(hidden_dim + input_dim, hidden_dim, 3, padding=1)
        self.convr = nn.Conv2d(hidden_dim + input_dim, hidden_dim, 3, padding=1)
        self.convq = nn.Conv2d(hidden_dim + input_dim, hidden_dim, 3, padding=1)

    def forward(
        self, h: torch.Tensor, cz: torch.Tensor, cr: torch.Tensor, cq: torch.Tensor, *inputs: torch.Tensor
    ) -> torch.Tensor:
        x = torch.cat(inputs, dim=1)
        hx = torch.cat([h, x], dim=1)
        z = torch.sigmoid(self.convz(hx) + cz)
        r = torch.sigmoid(self.convr(hx) + cr)
        q = torch.tanh(self.convq(torch.cat([r * h, x], dim=1)) + cq)
        return (1 - z) * h + z * q


class MotionEncoder(nn.Module):
    """Correlation samples and the current flow, encoded for the finest GRU (flow passed through)."""

    def __init__(self, config: ModelConfig):
        super().__init__()
        corr_planes = config.corr_levels * (2 * config.corr_radius + 1)
        half = config.motion_dim // 2
        self.convc1 = nn.Conv2d(corr_planes, half, 1)
        self.convc2 = nn.Conv2d(half, half, 3, padding=1)
        self.convf1 = nn.Conv2d(2, half, 7, padding=3)
        self.convf2 = nn.Conv2d(half, half, 3, padding=1)
        self.conv = nn.Conv2d(2 * half, config.motion_dim - 2, 3, padding=1)

    def forward(self, flow: torch.Tensor, corr: torch.Tensor) -> torch.Tensor:
        corr = F.relu(self.convc2(F.relu(self.convc1(corr))))
        motion = F.relu(self.convf2(F.relu(self.convf1(flow))))
        return torch.cat([F.relu(self.conv(torch.cat([corr, motion], dim=1))), flow], dim=1)


class FlowHead(nn.Module):
    def __init__(self, input_dim: int, hidden_dim: int):
        super().__init__()
        self.conv1 = nn.Conv2d(input_dim, hidden_dim, 3, padding=1)
        self.conv2 = nn.Conv2d(hidden_dim, 2, 3, padding=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv2(F.relu(self.conv1(x)))


class MultiUpdateBlock(nn.Module):
    """One refinement step over GRUs at 1/2**n (``gru08``), 1/2**(n+1) (``gru16``), 1/2**(n+2) (``gru32``)."""

    def __init__(self, config: ModelConfig):
        super().__init__()
        hidden = config.hidden_dim
        self.encoder = MotionEncoder(config)
        self.gru08 = ConvGRU(hidden, config.motion_dim + hidden)
        self.gru16 = ConvGRU(hidden, 2 * hidden)
        self.gru32 = ConvGRU(hidden, hidden)
        self.flow_head = FlowHead(hidden, config.head_dim)
        self.mask = nn.Sequential(
            nn.Conv2d(hidden, config.head_dim, 3, padding=1),
            nn.ReLU(inplace=True),
            nn.Conv2d(config.head_dim, 9 * config.downsample_factor**2, 1),
        )

    def forward(
        self, net: list[torch.Tensor], context: list[tuple[torch.Tensor, ...]], corr: torch.Tensor, flow: torch.Tensor
    ) -> tuple[list[torch.Tensor], torch.Tensor, torch.Tensor]:
        """New hidden states, the convex-upsampling mask logits and the flow update (B,2,H,W)."""
        net = list(net)
        net[2] = self.gru32(net[2], *context[2], _pool2x(net[1]))
        net[1] = self.gru16(net[1], *context[1], _pool2x(net[0]), _resize(net[2], net[1]))
        net[0] = self.gru08(net[0], *context[0], self.encoder(flow, corr), _resize(net[1], net[0]))
        return net, 0.25 * self.mask(net[0]), self.flow_head(net[0])


def _pool2x(x: torch.Tensor) -> torch.Tensor:
    return F.avg_pool2d(x, 3, stride=2, padding=1)


def _resize(x: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    return F.interpolate(x, like.shape[2:], mode="bilinear", align_corners=True)
