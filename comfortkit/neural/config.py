"""Size of a RAFT-Stereo network: the original's defaults and a small CPU preset."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class ModelConfig:
    """Architecture hyper-parameters (Lipson et al., 3DV 2021; names as in its ``train_stereo.py``).

    ``encoder_dims``: widths of the three residual stages of both encoders (original 64/96/128).
    ``feature_dim``: matching-feature channels (256). ``hidden_dim``: GRU state and context
    channels at every level (128). ``motion_dim``: motion-encoder output (128).
    ``head_dim``: hidden width of the disparity head and upsampling mask (256).
    ``corr_levels``/``corr_radius``: correlation pyramid depth and lookup radius (4, 4).
    ``n_downsample``: features at 1/2**n of the image width (2). Norms: none, batch, group, instance.
    """

    encoder_dims: tuple[int, int, int] = (64, 96, 128)
    feature_dim: int = 256
    hidden_dim: int = 128
    motion_dim: int = 128
    head_dim: int = 256
    corr_levels: int = 4
    corr_radius: int = 4
    n_downsample: int = 2
    feature_norm: str = "instance"
    context_norm: str = "batch"

    @classmethod
    def small(cls) -> ModelConfig:
        """2.2 M parameters at 1/8 resolution (the original: 11.1 M at 1/4): a 2-core CPU trains it in minutes."""
        return cls(encoder_dims=(32, 48, 64), feature_dim=64, hidden_dim=48, motion_dim=64, head_dim=64, n_downsample=3)

    @property
    def downsample_factor(self) -> int:
        return 2**self.n_downsample

    @property
    def size_divisor(self) -> int:
        """Input sides must be multiples of this: the coarsest GRU runs at 1/2**(n_downsample + 2)."""
        return 2 ** (self.n_downsample + 2)

    def to_dict(self) -> dict:
        return {key: list(value) if isinstance(value, tuple) else value for key, value in asdict(self).items()}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> ModelConfig:
        fields: dict[str, Any] = {
            key: tuple(value) if isinstance(value, list) else value for key, value in values.items()
        }
        return cls(**fields)
