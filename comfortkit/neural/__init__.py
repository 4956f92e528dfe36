"""A signed RAFT-Stereo matcher and the seed paper's signed fine-tuning recipe, in torch.

torch is the optional ``neural`` extra: modules here import it through ``require_torch``, so
using them without torch gives one clear UserError instead of an ImportError.
"""

from __future__ import annotations

from types import ModuleType

from comfortkit.errors import UserError

INSTALL_HINT = "install the neural extra: pip install 'comfortkit[neural]' torch==2.13.0"


def require_torch() -> ModuleType:
    """The torch module, or a UserError that says how to install it."""
    try:
        import torch
    except ImportError as error:
        raise UserError(f"The neural matcher needs torch; {INSTALL_HINT}.") from error
    return torch
