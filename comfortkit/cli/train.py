"""`comfort train`: fine-tune or train RAFT-Stereo with the seed paper's signed recipe (needs the neural extra)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from comfortkit.cli.options import OUTPUTS, PERFORMANCE, parse_numbers
from comfortkit.errors import UserError

MODEL_SIZES = ("small", "raft-stereo")


DATA_AND_MODEL = "Data and model"
TRAINING = "Training"


def train(
    data: Annotated[
        list[Path],
        typer.Argument(
            metavar="FOLDER…",
            help="Pair folders (left/right or im0/im1 + disp*.pfm or disp*_x<scale>.png), a SceneFlow root "
            "(frames_*pass/, disparity/) or a KITTI root (image_2/, image_3/, disp_occ_0/).",
        ),
    ],
    *,
    weights: Annotated[
        Path | None,
        typer.Option(
            metavar="FILE",
            help="Start from an original raftstereo-*.pth or a `comfort train` checkpoint.",
            rich_help_panel=DATA_AND_MODEL,
        ),
    ] = None,
    model: Annotated[
        str,
        typer.Option(
            metavar="SIZE",
            help=f"Network size without --weights: {', '.join(MODEL_SIZES)}.",
            rich_help_panel=DATA_AND_MODEL,
        ),
    ] = "small",
    resume: Annotated[
        bool,
        typer.Option(help="Continue the run saved in --out with its saved settings.", rich_help_panel=DATA_AND_MODEL),
    ] = False,
    steps: Annotated[
        int, typer.Option(min=1, help="Optimiser steps (paper: 30-40k).", rich_help_panel=TRAINING)
    ] = 1000,
    batch_size: Annotated[int, typer.Option(min=1, help="Crops per optimiser step.", rich_help_panel=TRAINING)] = 4,
    crop: Annotated[
        str, typer.Option(metavar="HxW", help="Training crop in px (paper: 320x480).", rich_help_panel=TRAINING)
    ] = "320x480",
    lr: Annotated[float, typer.Option(help="OneCycle peak learning rate of AdamW.", rich_help_panel=TRAINING)] = 2e-4,
    iterations: Annotated[
        int, typer.Option(min=1, help="GRU iterations per training forward pass.", rich_help_panel=TRAINING)
    ] = 16,
    deltas_px: Annotated[
        str,
        typer.Option(
            metavar="LIST",
            help="ZDP shifts Δ, px at 960 px (scaled per pair), comma-separated; d' = d - Δ.",
            rich_help_panel=TRAINING,
        ),
    ] = "-16,0,16,24,32",
    unshifted_fraction: Annotated[
        float, typer.Option(min=0.0, max=1.0, help="Share of every batch kept at Δ = 0.", rich_help_panel=TRAINING)
    ] = 0.5,
    freeze: Annotated[
        list[str] | None,
        typer.Option(
            metavar="GROUP",
            help="Keep fixed: features (the paper's frozen matching encoder) or context. Repeatable.",
            rich_help_panel=TRAINING,
        ),
    ] = None,
    seed: Annotated[int, typer.Option(help="Seeds the initial weights and every batch.", rich_help_panel=TRAINING)] = 0,
    out: Annotated[
        Path,
        typer.Option(
            metavar="DIR",
            help="Run folder: checkpoint.pt (written atomically) and loss.csv.",
            rich_help_panel=OUTPUTS,
        ),
    ],
    checkpoint_every: Annotated[
        int, typer.Option(min=1, help="Steps between checkpoints.", rich_help_panel=OUTPUTS)
    ] = 500,
    device: Annotated[
        str,
        typer.Option(
            help="auto (cuda if present), cpu or cuda[:N]; cuda runs FP16 autocast.", rich_help_panel=PERFORMANCE
        ),
    ] = "auto",
) -> None:
    """Train a signed RAFT-Stereo: crops whose right view moves by Δ, relabelled d' = d - Δ (AdamW + OneCycle)."""
    from comfortkit.runtime.writing import ensure_writable_folder

    if not (math.isfinite(lr) and lr > 0):
        raise UserError(f"--lr must be a positive learning rate, e.g. 2e-4, not {lr}.")
    crop_hw_px = _crop(crop)
    deltas = tuple(parse_numbers(deltas_px, "--deltas-px", "-16,0,16,24,32"))
    if not deltas or not all(math.isfinite(d) for d in deltas):
        raise UserError(
            f"--deltas-px takes finite numbers separated by commas (e.g. -16,0,16,24,32), not '{deltas_px}'."
        )
    if weights is None and not resume and model not in MODEL_SIZES:
        raise UserError(f"Unknown model size '{model}'; choose {' or '.join(MODEL_SIZES)}.")
    ensure_writable_folder(out, "--out")

    from comfortkit.neural import require_torch

    torch = require_torch()
    from comfortkit.neural.checkpoint import load_model
    from comfortkit.neural.config import ModelConfig
    from comfortkit.neural.datasets import find_pairs
    from comfortkit.neural.device import resolve_device
    from comfortkit.neural.model import RaftStereo
    from comfortkit.neural.training import CHECKPOINT_NAME, TrainSettings
    from comfortkit.neural.training import train as run

    torch.manual_seed(seed)
    target = resolve_device(device)
    if resume:
        network, _ = load_model(out / CHECKPOINT_NAME, target)
    elif weights is not None:
        network, _ = load_model(weights, target)
    else:
        network = RaftStereo(ModelConfig.small() if model == "small" else ModelConfig()).to(target)
    divisor = network.config.size_divisor
    if any(side % divisor for side in crop_hw_px):
        raise UserError(f"--crop {crop}: both sides must be multiples of {divisor} px for this network (e.g. 320x480).")
    settings = TrainSettings(
        steps=steps,
        batch_size=batch_size,
        crop_hw_px=crop_hw_px,
        deltas_px_at_960=deltas,
        unshifted_fraction=unshifted_fraction,
        lr_peak=lr,
        iterations=iterations,
        freeze=tuple(freeze or ()),
        checkpoint_every=checkpoint_every,
        seed=seed,
    )
    path = run(network, find_pairs(data), settings, out, resume=resume)
    typer.echo(f"checkpoint: {path}")


def _crop(text: str) -> tuple[int, int]:
    """``HxW`` in px, both sides positive."""
    try:
        height, width = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UserError(f"--crop '{text}' is not HxW in px, e.g. 320x480.") from None
    if height <= 0 or width <= 0:
        raise UserError(f"--crop {text}: both sides must be positive px, e.g. 320x480.")
    return height, width
