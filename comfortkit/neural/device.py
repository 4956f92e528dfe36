"""Where the network runs: CUDA when present (FP16 autocast, as the seed paper trains), else CPU."""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING

from comfortkit.errors import UserError
from comfortkit.neural import require_torch

if TYPE_CHECKING:
    import torch  # torch's own types; at run time require_torch, whose UserError says how to install it
else:
    torch = require_torch()


def resolve_device(name: str | None = None) -> torch.device:
    """``None``/"auto": cuda if available, else cpu; otherwise the named torch device."""
    if name in (None, "auto"):
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError as error:
        raise UserError(f"Unknown device '{name}'; use auto, cpu or cuda.") from error
    if device.type == "cuda" and not torch.cuda.is_available():
        raise UserError(f"Device '{name}' was asked for but torch sees no CUDA GPU; use --device cpu.")
    return device


def autocast(device: torch.device) -> contextlib.AbstractContextManager[None]:
    """FP16 mixed precision on CUDA; a no-op elsewhere."""
    if device.type == "cuda":
        return torch.autocast("cuda", dtype=torch.float16)
    return contextlib.nullcontext()
