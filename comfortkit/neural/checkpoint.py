"""comfortkit's own RAFT-Stereo checkpoints (config, weights, optimiser, schedule, step), and loading either kind.

A comfortkit checkpoint is a dict ``{"format": FORMAT, "config": ModelConfig.to_dict(),
"model": state_dict, "optimizer": ..., "scheduler": ..., "step": int, "settings": dict}``
written with ``torch.save`` through ``comfortkit.runtime.writing.atomic_path``, so an interrupted write
(Ctrl-C included) leaves neither a truncated checkpoint nor its temporary file.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from comfortkit.errors import UserError
from comfortkit.neural import raft_stereo_weights, require_torch
from comfortkit.neural.config import ModelConfig
from comfortkit.neural.model import RaftStereo
from comfortkit.runtime.writing import atomic_path

if TYPE_CHECKING:
    import torch  # torch's own types; at run time require_torch, whose UserError says how to install it
else:
    torch = require_torch()

FORMAT = "comfortkit-raft-stereo/1"


def save_checkpoint(
    path: str | Path,
    model: RaftStereo,
    optimizer: torch.optim.Optimizer | None = None,
    scheduler: torch.optim.lr_scheduler.LRScheduler | None = None,
    step: int = 0,
    settings: dict | None = None,
) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "config": model.config.to_dict(),
        "model": model.state_dict(),
        "optimizer": None if optimizer is None else optimizer.state_dict(),
        "scheduler": None if scheduler is None else scheduler.state_dict(),
        "step": int(step),
        "settings": settings or {},
    }
    with atomic_path(path) as temporary:
        torch.save(payload, temporary)
    return path


def read_checkpoint(path: str | Path) -> dict:
    """The raw contents of a checkpoint file (tensors on CPU), with one-sentence errors for bad files."""
    path = Path(path)
    if not path.is_file():
        raise UserError(
            f"Weights file '{path}' does not exist; give a RAFT-Stereo .pth or a checkpoint written by `comfort train`."
        )
    try:
        contents = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch's unpickler fails on foreign bytes with many error types
        raise UserError(
            f"'{path}' is not a torch checkpoint ({type(error).__name__}); give a RAFT-Stereo .pth or a "
            "`comfort train` checkpoint."
        ) from None
    if not isinstance(contents, dict):
        raise UserError(
            f"'{path}' holds a {type(contents).__name__}, not a state dict or a `comfort train` checkpoint."
        )
    return contents


def load_model(path: str | Path, device: torch.device | str | None = None) -> tuple[RaftStereo, dict]:
    """A RaftStereo (in eval mode) from a comfortkit or an original RAFT-Stereo checkpoint, and the file's contents."""
    contents = read_checkpoint(path)
    if contents.get("format") == FORMAT:
        try:
            config = ModelConfig.from_dict(contents["config"])
        except TypeError as error:
            raise UserError(f"'{path}' has a model config comfortkit does not know ({error}).") from None
        state = contents["model"]
    elif raft_stereo_weights.is_raft_stereo_state(contents):
        state = raft_stereo_weights.map_keys(contents)
        config = raft_stereo_weights.config_from_state(state, str(path))
    else:
        raise UserError(
            f"'{path}' is neither a RAFT-Stereo state dict nor a `comfort train` checkpoint "
            f"(no '{raft_stereo_weights.MARKER_KEY}' key)."
        )
    model = RaftStereo(config)
    load_state(model, state, str(path))
    return model.to(device or "cpu").eval(), contents


def load_state(model: RaftStereo, state: dict, source: str) -> None:
    """Load ``state`` into ``model`` if its names and shapes match exactly; else a UserError naming the misfits."""
    expected = model.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    misshapen = sorted(
        key
        for key in set(expected) & set(state)
        if not hasattr(state[key], "shape") or tuple(state[key].shape) != tuple(expected[key].shape)
    )
    if missing or unexpected or misshapen:
        misfits = (("missing", missing), ("unexpected", unexpected), ("of another shape", misshapen))
        parts = [f"{len(names)} {label} (e.g. {', '.join(names[:3])})" for label, names in misfits if names]
        raise UserError(f"The weights in '{source}' do not fit the RAFT-Stereo network: keys {'; '.join(parts)}.")
    model.load_state_dict(state)
