"""The two CNN encoders of RAFT-Stereo: matching features (``fnet``) and GRU context (``cnet``).

Module names follow the original (princeton-vl/RAFT-Stereo, ``core/extractor.py``) so its
checkpoints load by name; see ``raft_stereo_weights``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from comfortkit.neural import require_torch

if TYPE_CHECKING:
    import torch  # torch's own types; at run time require_torch, whose UserError says how to install it
else:
    torch = require_torch()
nn = torch.nn


def make_norm(kind: str, channels: int) -> nn.Module:
    """A normalisation layer by name: none, batch, group (channels/8 groups) or instance (no affine)."""
    if kind == "batch":
        return nn.BatchNorm2d(channels)
    if kind == "group":
        return nn.GroupNorm(max(1, channels // 8), channels)
    if kind == "instance":
        return nn.InstanceNorm2d(channels)
    if kind == "none":
        return nn.Identity()
    raise ValueError(f"unknown norm '{kind}'")


class ResidualBlock(nn.Module):
    """Two 3x3 convolutions with a skip; a strided 1x1 projection when the shape changes."""

    def __init__(self, in_dim: int, out_dim: int, norm: str, stride: int = 1):
        super().__init__()
        self.conv1 = nn.Conv2d(in_dim, out_dim, 3, padding=1, stride=stride)
        self.conv2 = nn.Conv2d(out_dim, out_dim, 3, padding=1)
        self.norm1 = make_norm(norm, out_dim)
        self.norm2 = make_norm(norm, out_dim)
        self.relu = nn.ReLU(inplace=True)
        self.downsample = None
        if stride != 1 or in_dim != out_dim:
            self.downsample = nn.Sequential(nn.Conv2d(in_dim, out_dim, 1, stride=stride), make_norm(norm, out_dim))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.relu(self.norm1(self.conv1(x)))
        y = self.relu(self.norm2(self.conv2(y)))
        return self.relu(y + (x if self.downsample is None else self.downsample(x)))


class _Trunk(nn.Module):
    """7x7 stem and three residual stages, to 1/2**n_downsample of the input."""

    layer1: nn.Sequential  # the stages, set by name in __init__
    layer2: nn.Sequential
    layer3: nn.Sequential

    def __init__(self, dims: tuple[int, int, int], norm: str, n_downsample: int):
        super().__init__()
        self.conv1 = nn.Conv2d(3, dims[0], 7, stride=1 + (n_downsample > 2), padding=3)
        self.norm1 = make_norm(norm, dims[0])
        self.relu1 = nn.ReLU(inplace=True)
        strides = (1, 1 + (n_downsample > 1), 1 + (n_downsample > 0))
        in_dims = (dims[0],) + tuple(dims[:2])
        for i, (in_dim, dim, stride) in enumerate(zip(in_dims, dims, strides), start=1):
            setattr(self, f"layer{i}", _stage(in_dim, dim, norm, stride))

    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        x = self.relu1(self.norm1(self.conv1(x)))
        return self.layer3(self.layer2(self.layer1(x)))

    def init_weights(self) -> None:
        for module in self.modules():
            if isinstance(module, nn.Conv2d):
                nn.init.kaiming_normal_(module.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(module, (nn.BatchNorm2d, nn.GroupNorm)):
                nn.init.ones_(module.weight)
                nn.init.zeros_(module.bias)


def _stage(in_dim: int, dim: int, norm: str, stride: int) -> nn.Sequential:
    return nn.Sequential(ResidualBlock(in_dim, dim, norm, stride), ResidualBlock(dim, dim, norm, 1))


class FeatureEncoder(_Trunk):
    """Per-pixel matching features at 1/2**n_downsample, shared by both views."""

    def __init__(self, dims: tuple[int, int, int], output_dim: int, norm: str, n_downsample: int):
        super().__init__(dims, norm, n_downsample)
        self.conv2 = nn.Conv2d(dims[2], output_dim, 1)
        self.init_weights()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv2(self.trunk(x))


class ContextEncoder(_Trunk):
    """Left-view GRU initial states and context at three scales (1/2**n, 1/2**(n+1), 1/2**(n+2)).

    Each scale has two heads, hidden state then context, both ``hidden_dim`` channels.
    """

    def __init__(self, dims: tuple[int, int, int], hidden_dim: int, norm: str, n_downsample: int):
        super().__init__(dims, norm, n_downsample)
        width = dims[2]
        self.layer4 = _stage(width, width, norm, 2)
        self.layer5 = _stage(width, width, norm, 2)

        def residual_head() -> nn.Sequential:
            return nn.Sequential(ResidualBlock(width, width, norm), nn.Conv2d(width, hidden_dim, 3, padding=1))

        self.outputs08 = nn.ModuleList(residual_head() for _ in range(2))
        self.outputs16 = nn.ModuleList(residual_head() for _ in range(2))
        self.outputs32 = nn.ModuleList(nn.Conv2d(width, hidden_dim, 3, padding=1) for _ in range(2))
        self.init_weights()

    def forward(self, x: torch.Tensor) -> list[list[torch.Tensor]]:
        x08 = self.trunk(x)
        x16 = self.layer4(x08)
        x32 = self.layer5(x16)
        levels = ((x08, self.outputs08), (x16, self.outputs16), (x32, self.outputs32))
        return [[head(x) for head in heads] for x, heads in levels]
