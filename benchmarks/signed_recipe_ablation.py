"""The seed paper's R1 ablation at toy scale: does signed supervision make RAFT-Stereo work behind the screen?

Same small RaftStereo (ModelConfig.small), same steps, trained from scratch on crops of the
three shared Middlebury pairs and motorcycle (teddy and motorcycle at half width), each first
re-positioned so its farthest point has d ≈ +1 px (``FAR_POINT_PX``):

- (a) ``zero_only``: Δ = 0 only, so the network only ever sees d > 0 (the released-model situation);
- (b) ``signed``: the recipe, Δ ∈ {-16, 0, +16, +24, +32} px at 960 px width (scaled to each
  pair's width), half of every batch unshifted;
- (c) ``frozen``: the recipe again, starting from (a)'s final weights with (a)'s matching-feature
  encoder frozen (the paper's "frozen features": the one-sided model's features, decoder retrained).

Training uses the top 75 % of each pair's rows; evaluation the held-out bottom 25 %, at the
same width, every Δ, EPE over supervised pixels (known truth, match inside the right view),
mean over the four pairs; also the EPE over the pixels behind the screen alone. (a) is also
evaluated through the re-position wrapper (``raft-reposition``: shift by 2.9 %W, match,
subtract). Deviations from the paper for a 2-core CPU: 2.2 M parameters at 1/8 resolution,
64x128 crops, batch 4, 6 GRU iterations in training (12 at test), peak LR 1e-3 (training
from scratch, not fine-tuning), hundreds of steps instead of 30 k. (a) and (b) train in
parallel, one torch thread each. Run from the repository root:

    python benchmarks/signed_recipe_ablation.py --quick --json results.json   # 300 steps, < 10 min on 2 cores
    python benchmarks/signed_recipe_ablation.py                               # 1200 steps, writes results/
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from comfortkit.constants import BEHIND_THRESHOLD_PX, PAPER_DELTAS_PX, delta_at_width_px
from comfortkit.io.pairs import StereoPair, load_shared_pair, motorcycle, resize_pair, shift_zdp
from comfortkit.runtime.writing import write_text_atomic

RESULTS = Path(__file__).resolve().parent / "results"
SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "pairs"
EVAL_DELTAS_PX_AT_960 = tuple(int(d) for d in PAPER_DELTAS_PX)
TRAIN_ROWS = 0.75
STEPS = {"quick": 300, "full": 1200}
BASE = dict(batch_size=4, crop_hw_px=(64, 128), lr_peak=1e-3, iterations=6, seed=0)
HALVED = ("teddy", "motorcycle")
"""Pairs used at half width (d up to 26 / 30 px), so 64x128 crops see enough of the scene."""
FAR_POINT_PX = 1
"""Each pair is first re-positioned so its farthest point sits at d ≈ +1 px (the ZDP at the far
end of the scene, as SceneFlow-trained models assume): (a) sees only d > 0, and Δ = +32 then
puts much of every scene behind the screen."""
VARIANTS = {
    "zero_only": dict(deltas_px_at_960=(0.0,), unshifted_fraction=1.0),
    "signed": dict(unshifted_fraction=0.5),
    "frozen": dict(unshifted_fraction=0.5, freeze=("features",)),
}
TARGET_RATIO, TARGET_DELTA0_SLACK = 3.0, 0.2
"""Issue 5: (b)'s EPE at Δ=+32 ≥ 3x lower than (a)'s, (b) within 20 % of (a) at Δ=0."""


def split_pairs() -> tuple[list[StereoPair], list[StereoPair]]:
    """Each pair's top rows for training, the held-out bottom rows for evaluation."""
    pairs = [load_shared_pair(SHARED / name) for name in ("tsukuba", "venus", "teddy")] + [motorcycle()]
    pairs = [resize_pair(p, p.width_px // 2) if p.name in HALVED else p for p in pairs]
    pairs = [shift_zdp(p, int(np.floor(np.nanmin(p.disparity_px))) - FAR_POINT_PX) for p in pairs]

    def rows(pair: StereoPair, start: float, stop: float) -> StereoPair:
        height = pair.left.shape[0]
        window = slice(int(start * height), int(stop * height))
        return StereoPair(pair.name, pair.left[window], pair.right[window], pair.disparity_px[window])

    return [rows(p, 0, TRAIN_ROWS) for p in pairs], [rows(p, TRAIN_ROWS, 1) for p in pairs]


def _worker_init() -> None:
    import torch

    torch.set_num_threads(1)
    torch.set_flush_denormal(True)


def train_variant(name: str, steps: int, work: Path) -> float:
    """Train one variant into ``work/name``; its wall time in s."""
    import torch

    from comfortkit.neural.checkpoint import load_model
    from comfortkit.neural.config import ModelConfig
    from comfortkit.neural.model import RaftStereo
    from comfortkit.neural.training import TrainSettings, train

    started = time.perf_counter()
    torch.manual_seed(0)
    if name == "frozen":
        model, _ = load_model(work / "zero_only" / "checkpoint.pt")
    else:
        model = RaftStereo(ModelConfig.small())
    train(model, split_pairs()[0], TrainSettings(steps=steps, **BASE, **VARIANTS[name]), work / name, progress=False)
    return time.perf_counter() - started


def evaluate(name: str, work: Path, reposition: bool = False) -> dict:
    """Per Δ, means over the held-out pairs: EPE, bad-3, EPE behind the screen, share of scored pixels behind."""
    from comfortkit.disparity import SearchRange
    from comfortkit.matchers import create
    from comfortkit.neural.signed_batches import supervised

    matcher = create(
        "raft-reposition" if reposition else "raft", weights=str(work / name / "checkpoint.pt"), device="cpu"
    )
    rows = {}
    for delta in EVAL_DELTAS_PX_AT_960:
        epe, bad3, behind, epe_behind = [], [], [], []
        for pair in split_pairs()[1]:
            moved = shift_zdp(pair, delta_at_width_px(delta, pair.width_px))
            scored = supervised(moved.disparity_px)
            width = pair.width_px
            estimate = matcher.match(moved.left, moved.right, SearchRange(-width / 2, width / 2)).px
            error = np.abs(estimate - moved.disparity_px)[scored]
            epe.append(float(error.mean()))
            bad3.append(float((error > 3).mean() * 100))
            is_behind = moved.disparity_px[scored] < BEHIND_THRESHOLD_PX
            behind.append(float(is_behind.mean() * 100))
            if is_behind.any():
                epe_behind.append(float(error[is_behind].mean()))
        rows[delta] = {
            "epe_px": float(np.mean(epe)),
            "bad3_pct": float(np.mean(bad3)),
            "behind_pct": float(np.mean(behind)),
            "epe_behind_px": float(np.mean(epe_behind)) if epe_behind else None,
            "epe_px_per_pair": dict(zip([p.name for p in split_pairs()[1]], np.round(epe, 3).tolist())),
        }
    return rows


def run(steps: int, work: Path) -> dict:
    context = multiprocessing.get_context("spawn")
    with context.Pool(2, initializer=_worker_init) as pool:
        first = {n: pool.apply_async(train_variant, (n, steps, work)) for n in ("zero_only", "signed")}
        seconds = {n: job.get() for n, job in first.items()}
        frozen = pool.apply_async(train_variant, ("frozen", steps, work))
        evals = {n: pool.apply_async(evaluate, (n, work)) for n in ("zero_only", "signed")}
        evals["zero_only_reposition"] = pool.apply_async(evaluate, ("zero_only", work, True))
        seconds["frozen"] = frozen.get()
        evals["frozen"] = pool.apply_async(evaluate, ("frozen", work))
        table = {n: job.get() for n, job in evals.items()}
    return {"seconds": seconds, "epe": table}


def summary(result: dict, steps: int, wall_s: float) -> dict:
    epe = result["epe"]
    out = {f"epe_delta{d}_{v}": epe[v][d]["epe_px"] for v in ("zero_only", "signed", "frozen") for d in (0, 32)}
    out.update(
        {
            "epe_delta32_zero_only_reposition": epe["zero_only_reposition"][32]["epe_px"],
            **{f"epe_behind_delta32_{v}": epe[v][32]["epe_behind_px"] for v in epe},
            "ratio_delta32_zero_only_over_signed": out["epe_delta32_zero_only"] / out["epe_delta32_signed"],
            "delta0_signed_over_zero_only": out["epe_delta0_signed"] / out["epe_delta0_zero_only"],
            "steps": steps,
            "train_seconds": result["seconds"],
            "wall_seconds": wall_s,
            "machine": (
                f"{multiprocessing.cpu_count()}-core CPU ({platform.processor() or platform.machine()}), "
                "torch CPU, no GPU"
            ),
            "per_delta": {v: {str(d): row for d, row in rows.items()} for v, rows in epe.items()},
        }
    )
    out["target_met"] = (
        out["ratio_delta32_zero_only_over_signed"] >= TARGET_RATIO
        and out["delta0_signed_over_zero_only"] <= 1 + TARGET_DELTA0_SLACK
    )
    return out


def markdown(out: dict) -> str:
    labels = {
        "zero_only": "(a) Δ = 0 only",
        "signed": "(b) signed recipe",
        "frozen": "(c) signed, (a)'s features frozen",
        "zero_only_reposition": "(a) + re-position 2.9 %W",
    }
    head = " | ".join(f"Δ={d:+d}" if d else "Δ=0" for d in EVAL_DELTAS_PX_AT_960)
    lines = [
        "# Signed recipe ablation (seed paper R1, toy scale)",
        "",
        f"Machine: {out['machine']}. {out['steps']} steps per variant; wall time {out['wall_seconds']:.0f} s "
        f"(train s: " + ", ".join(f"{k} {v:.0f}" for k, v in out["train_seconds"].items()) + ").",
        "",
        "EPE px on held-out rows (bottom 25 % of tsukuba, venus, teddy and motorcycle, the last two at half width), "
        "mean over the four pairs; Δ in px at 960 px width, scaled to each pair's:",
        "",
        f"| variant | {head} | bad-3 % at Δ=+32 | EPE behind the screen at Δ=+32 |",
        "|---" * (len(EVAL_DELTAS_PX_AT_960) + 3) + "|",
    ]
    for variant, label in labels.items():
        rows = out["per_delta"][variant]
        cells = " | ".join(f"{rows[str(d)]['epe_px']:.2f}" for d in EVAL_DELTAS_PX_AT_960)
        lines.append(f"| {label} | {cells} | {rows['32']['bad3_pct']:.1f} | {rows['32']['epe_behind_px']:.2f} |")
    behind = " / ".join(f"{out['per_delta']['signed'][str(d)]['behind_pct']:.0f}" for d in EVAL_DELTAS_PX_AT_960)
    per_pair = ", ".join(
        f"{name} {a:.2f} vs {b:.2f}"
        for name, a, b in zip(
            out["per_delta"]["zero_only"]["32"]["epe_px_per_pair"],
            out["per_delta"]["zero_only"]["32"]["epe_px_per_pair"].values(),
            out["per_delta"]["signed"]["32"]["epe_px_per_pair"].values(),
        )
    )
    lines += [
        "",
        f"Scored pixels behind the screen (d < -0.5 px), % per Δ: {behind}.",
        f"EPE at Δ=+32 per pair, (a) vs (b): {per_pair}.",
        "",
        f"Target: (a)/(b) EPE at Δ=+32 ≥ {TARGET_RATIO:.0f}: **{out['ratio_delta32_zero_only_over_signed']:.1f}**; "
        f"(b)/(a) at Δ=0 ≤ {1 + TARGET_DELTA0_SLACK:.1f}: **{out['delta0_signed_over_zero_only']:.2f}** → "
        f"{'met' if out['target_met'] else 'NOT met'}.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help=f"{STEPS['quick']} steps per variant (< 10 min on 2 cores)"
    )
    parser.add_argument("--steps", type=int, help="override the number of steps")
    parser.add_argument("--json", type=Path, help="write the figures as JSON here")
    parser.add_argument("--out", type=Path, help="write the Markdown table here (default: results/ unless --quick)")
    args = parser.parse_args()
    steps = args.steps or STEPS["quick" if args.quick else "full"]
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as work:
        result = run(steps, Path(work))
    out = summary(result, steps, time.perf_counter() - started)
    table = markdown(out)
    print(table)
    if args.json:
        write_text_atomic(args.json, json.dumps(out, indent=2) + "\n")
    md_path = args.out or (None if args.quick else RESULTS / "signed_recipe_ablation.md")
    if md_path:
        write_text_atomic(md_path, table)
        if not args.json:
            write_text_atomic(md_path.with_suffix(".json"), json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
