"""Checkpoints of the original RAFT-Stereo (princeton-vl/RAFT-Stereo) in comfortkit's RaftStereo.

Expected file: a ``torch.save``d state dict as the original's ``train_stereo.py`` writes and
``download_models.sh`` ships (``raftstereo-sceneflow.pth``, ``-middlebury.pth``, ``-eth3d.pth``),
keys ``module.``-prefixed (``nn.DataParallel``) or not, e.g. ``module.fnet.conv1.weight``,
``module.cnet.outputs08.0.1.weight``, ``module.context_zqr_convs.0.weight``,
``module.update_block.gru08.convz.weight``, ``module.update_block.mask.2.bias``.
Mapping: strip ``module.``; drop ``*.norm3.*`` (the original registers each residual
projection's norm twice, as ``norm3`` and ``downsample.1``); all else maps by name.
The architecture is read off the tensor shapes. Not supported: ``--shared_backbone``
checkpoints (``raftstereo-realtime.pth``).
"""

from __future__ import annotations

import math

from comfortkit.errors import UserError
from comfortkit.neural.config import ModelConfig

MARKER_KEY = "update_block.gru08.convz.weight"


def is_raft_stereo_state(state: dict) -> bool:
    return any(str(key).endswith(MARKER_KEY) for key in state)


def map_keys(state: dict) -> dict:
    """Original key names to comfortkit's: ``module.`` stripped, duplicate ``norm3`` aliases dropped."""
    mapped = {}
    for key, value in state.items():
        name = key[len("module.") :] if key.startswith("module.") else key
        if ".norm3." not in name:
            mapped[name] = value
    return mapped


def config_from_state(state: dict, source: str) -> ModelConfig:
    """The ModelConfig whose parameter shapes match a mapped RAFT-Stereo state dict."""
    if "conv2.1.weight" in state or "fnet.conv1.weight" not in state:
        raise UserError(
            f"'{source}' is a shared-backbone RAFT-Stereo checkpoint (e.g. raftstereo-realtime.pth), "
            "which comfortkit does not support; use raftstereo-sceneflow, -middlebury or -eth3d."
        )
    try:
        corr_planes = state["update_block.encoder.convc1.weight"].shape[1]
        mask_channels = state["update_block.mask.2.weight"].shape[0]
        config = ModelConfig(
            encoder_dims=tuple(state[f"fnet.layer{i}.0.conv1.weight"].shape[0] for i in (1, 2, 3)),
            feature_dim=state["fnet.conv2.weight"].shape[0],
            hidden_dim=state[MARKER_KEY].shape[0],
            motion_dim=state["update_block.encoder.conv.weight"].shape[0] + 2,
            head_dim=state["update_block.flow_head.conv1.weight"].shape[0],
            corr_levels=corr_planes // 9,
            corr_radius=4,
            n_downsample=int(round(math.log2(math.sqrt(mask_channels / 9)))),
            feature_norm=_norm_kind(state, "fnet"),
            context_norm=_norm_kind(state, "cnet"),
        )
    except KeyError as error:
        raise UserError(
            f"'{source}' lacks the RAFT-Stereo parameter {error}; is it a complete RAFT-Stereo checkpoint?"
        ) from None
    if corr_planes % 9:
        raise UserError(
            f"'{source}' has {corr_planes} correlation channels; comfortkit expects radius 4 (a multiple of 9)."
        )
    return config


def _norm_kind(state: dict, encoder: str) -> str:
    if f"{encoder}.norm1.running_mean" in state:
        return "batch"
    return "group" if f"{encoder}.norm1.weight" in state else "instance"
