"""The signed fine-tuning recipe (seed paper §4): AdamW + OneCycle on signed crops, sequence L1 loss.

Loss: RAFT-Stereo's, the L1 error of every iteration's estimate on supervised pixels,
weighted ``γ**(n-1-i)`` with ``γ = 0.9**(15/(n-1))`` (``train_stereo.py``). BatchNorm stays
frozen and gradients are clipped to norm 1, as there. One step's batch depends only on
``(seed, step)``, so a resumed run sees the same data as an uninterrupted one.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from comfortkit.constants import PAPER_DELTAS_PX
from comfortkit.errors import UserError
from comfortkit.io.pairs import StereoPair
from comfortkit.neural import require_torch
from comfortkit.neural.checkpoint import read_checkpoint, save_checkpoint
from comfortkit.neural.inference import to_tensor
from comfortkit.neural.model import RaftStereo
from comfortkit.neural.signed_batches import Batch, SignedCropSampler
from comfortkit.runtime.interrupts import check

if TYPE_CHECKING:
    import torch  # torch's own types; at run time require_torch, whose UserError says how to install it
    from rich.progress import Progress
else:
    torch = require_torch()

FREEZABLE = {"features": ("fnet",), "context": ("cnet", "context_zqr_convs")}
"""``features``: the matching-feature encoder (the paper's "frozen" variant); ``context``: the context encoder."""

CHECKPOINT_NAME = "checkpoint.pt"
LOG_NAME = "loss.csv"


@dataclass(frozen=True)
class TrainSettings:
    """Recipe settings; defaults are the seed paper's except ``steps`` (paper: 30–40 k)."""

    steps: int = 1000
    batch_size: int = 4
    crop_hw_px: tuple[int, int] = (320, 480)
    deltas_px_at_960: tuple[float, ...] = PAPER_DELTAS_PX
    unshifted_fraction: float = 0.5
    lr_peak: float = 2e-4
    weight_decay: float = 1e-5
    iterations: int = 16
    freeze: tuple[str, ...] = ()
    checkpoint_every: int = 500
    seed: int = 0

    def to_dict(self) -> dict:
        return {key: list(value) if isinstance(value, tuple) else value for key, value in asdict(self).items()}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> TrainSettings:
        fields: dict[str, Any] = {
            key: tuple(value) if isinstance(value, list) else value for key, value in values.items()
        }
        return cls(**fields)


def freeze(model: RaftStereo, groups: tuple[str, ...]) -> None:
    """Stop gradients to the named parameter groups (FREEZABLE)."""
    for group in groups:
        if group not in FREEZABLE:
            raise UserError(f"Cannot freeze '{group}'; choose from: {', '.join(FREEZABLE)}.")
        for name in FREEZABLE[group]:
            getattr(model, name).requires_grad_(False)


def sequence_loss(
    estimates: list[torch.Tensor], truth: torch.Tensor, valid: torch.Tensor, gamma: float = 0.9
) -> tuple[torch.Tensor, torch.Tensor]:
    """RAFT-Stereo's weighted L1 over iterations (px), and the last estimate's EPE (px)."""
    n = len(estimates)
    adjusted = gamma ** (15 / max(n - 1, 1))
    mask = valid.float()
    count = mask.sum().clamp(min=1)
    # a tensor: there is an estimate (the EPE reads the last), so sum's start 0 is added to one
    loss = cast(
        torch.Tensor,
        sum(adjusted ** (n - 1 - i) * ((e - truth).abs() * mask).sum() / count for i, e in enumerate(estimates)),
    )
    epe = ((estimates[-1] - truth).abs() * mask).sum() / count
    return loss, epe


def _tensors(batch: Batch, device: torch.device) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    truth = torch.from_numpy(np.nan_to_num(batch.disparity_px, nan=0.0)).to(device)[:, None]
    valid = torch.from_numpy(batch.valid).to(device)[:, None]
    return to_tensor(batch.left, device), to_tensor(batch.right, device), truth, valid


def train(
    model: RaftStereo,
    pairs: Sequence[StereoPair],
    settings: TrainSettings,
    out_dir: str | Path,
    resume: bool = False,
    progress: bool = True,
) -> Path:
    """Train ``model`` (on its device) on signed crops of ``pairs``; the final checkpoint's path.

    Writes ``out_dir/checkpoint.pt`` every ``checkpoint_every`` steps and at the end, and
    ``out_dir/loss.csv`` (step, loss_px, epe_px, lr, elapsed_s since this start). ``resume``: continue the run
    saved in ``out_dir/checkpoint.pt`` (weights, optimiser, schedule, step) with its saved
    settings, which replace ``settings``.
    """
    out_dir = Path(out_dir)
    checkpoint_path, log_path = out_dir / CHECKPOINT_NAME, out_dir / LOG_NAME
    saved = read_checkpoint(checkpoint_path) if resume else None
    if saved is not None:
        settings = TrainSettings.from_dict(saved["settings"])
    elif checkpoint_path.exists():
        raise UserError(
            f"'{checkpoint_path}' exists; pass --resume to continue that run or choose another output folder."
        )
    sampler = SignedCropSampler(pairs, settings.crop_hw_px, settings.deltas_px_at_960, settings.unshifted_fraction)
    device = next(model.parameters()).device
    freeze(model, settings.freeze)
    parameters = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.AdamW(parameters, lr=settings.lr_peak, weight_decay=settings.weight_decay, eps=1e-8)
    scheduler = torch.optim.lr_scheduler.OneCycleLR(
        optimizer,
        settings.lr_peak,
        total_steps=settings.steps + 100,
        pct_start=0.01,
        cycle_momentum=False,
        anneal_strategy="linear",
    )
    scaler = torch.amp.GradScaler(device.type, enabled=device.type == "cuda")
    step = 0
    if saved is not None:
        model.load_state_dict(saved["model"])
        optimizer.load_state_dict(saved["optimizer"])
        scheduler.load_state_dict(saved["scheduler"])
        step = saved["step"]
        _keep_log_until(log_path, step)
    out_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    with open(log_path, "a" if resume else "w", newline="", buffering=1) as log, _progress(progress) as bar:
        writer = csv.writer(log)
        if not resume:
            writer.writerow(["step", "loss_px", "epe_px", "lr", "elapsed_s"])
        task = bar.add_task("training", total=settings.steps, completed=step)
        model.train()
        while step < settings.steps:
            batch = sampler.batch(settings.batch_size, np.random.default_rng([settings.seed, step]))
            left, right, truth, valid = _tensors(batch, device)
            estimates = model(left, right, iterations=settings.iterations, all_iterations=True)
            loss, epe = sequence_loss(estimates, truth, valid)
            optimizer.zero_grad(set_to_none=True)
            scaler.scale(loss).backward()
            scaler.unscale_(optimizer)
            torch.nn.utils.clip_grad_norm_(parameters, 1.0)
            scaler.step(optimizer)
            scaler.update()
            scheduler.step()
            step += 1
            writer.writerow(
                [
                    step,
                    f"{loss.item():.4f}",
                    f"{epe.item():.4f}",
                    f"{scheduler.get_last_lr()[0]:.3e}",
                    f"{time.perf_counter() - started:.1f}",
                ]
            )
            bar.update(task, completed=step, description=f"training  loss {loss.item():.2f}  EPE {epe.item():.2f} px")
            if step % settings.checkpoint_every == 0 or step == settings.steps:
                save_checkpoint(checkpoint_path, model, optimizer, scheduler, step, settings.to_dict())
            check()
    return checkpoint_path


def _keep_log_until(log_path: Path, step: int) -> None:
    """Drop log rows past the checkpoint a run resumes from (they are trained again)."""
    if log_path.exists():
        lines = log_path.read_text().splitlines(keepends=True)
        log_path.write_text("".join(lines[:1] + [line for line in lines[1:] if int(line.split(",")[0]) <= step]))


def _progress(enabled: bool) -> Progress:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from comfortkit.runtime.console import console  # progress on stderr; stdout carries the checkpoint's path

    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        disable=not enabled,
        transient=False,
        console=console,
    )
