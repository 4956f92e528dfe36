"""The ZDPShift protocol (seed paper "Disparity Has a Sign"; docs/science.md §4) on pairs with ground truth.

Each pair is scaled to a fixed width (960 px by default, as in the paper; smaller pairs are
upscaled), its right view is moved right by Δ so that ``d' = d - Δ``, every matcher runs on it
over a fixed signed search range, and its dense output is scored against the relabelled truth.

Scored pixels: ground truth known, non-occluded (the pair's mask, or one derived from the
ground truth by ``visible_mask``), and matched inside the shifted right view. Every matcher
returns dense ``px`` (its own hole filling); EPE is over all scored pixels, dense as on KITTI,
so a matcher cannot improve by invalidating pixels; the share it marks invalid is reported
(``invalid_pct``) with the EPE over its valid pixels only (``epe_valid_px``).
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from comfortkit.constants import (
    BEHIND_THRESHOLD_PX,
    PAPER_DELTAS_PX,
    REFERENCE_WIDTH_PX,
    SEARCH_RANGE_PX,
    delta_at_width_px,
)
from comfortkit.disparity import SearchRange, lands_in_right_view
from comfortkit.errors import UserError
from comfortkit.io.pairs import StereoPair, resize_pair, shift_zdp, visible_mask
from comfortkit.matchers import DEFAULT_MATCHER, accepts, create, names
from comfortkit.matchers.base import Matcher
from comfortkit.matchers.fill import fill_from_background
from comfortkit.runtime.writing import atomic_path, write_text_atomic

WIDE_DELTAS_PX = (-96, -64, -32, -16, 0, 16, 24, 32, 64, 96)
"""Far beyond the paper's shifts, where range-limited matchers fail."""


@dataclass(frozen=True)
class Result:
    """One matcher on one pair at one ZDP shift; px at the bench width, shares in % of scored pixels."""

    matcher: str
    pair: str
    delta_px: int
    epe_px: float
    bad1_pct: float
    bad3_pct: float
    behind_true_pct: float
    behind_error_pct: float
    """|predicted − true| share of pixels behind the screen (d < −0.5 px), percentage points."""
    invalid_pct: float
    epe_valid_px: float
    scored_pct: float
    seconds: float
    """Wall time of ``match`` (fastest of the repeats)."""
    cpu_seconds: float
    """CPU time of ``match`` summed over its threads (fastest of the repeats): barely moved by other
    processes on a busy machine, and on an idle one an upper bound of the wall time of a compute-bound call."""


@dataclass(frozen=True)
class TemporalResult:
    """One matcher on a clip generated from one pair while the ZDP drifts (px at the bench width)."""

    matcher: str
    pair: str
    frames: int
    tepe_px: float
    """Mean ``|(d_t - d_{t-1}) - (d*_t - d*_{t-1})|`` over consecutive frames: flicker the truth does not have."""
    epe_px: float
    """Mean EPE over the clip's frames."""


def check_deltas(deltas_px: Iterable[float]) -> None:
    """Each Δ (px at 960 px) finite and within the search range, where its shifted scene can still be matched."""
    low, high = -SEARCH_RANGE_PX[1], -SEARCH_RANGE_PX[0]  # d' = d - Δ must stay inside the search range
    for delta in deltas_px:
        if not (math.isfinite(delta) and low <= delta <= high):
            raise UserError(
                f"--deltas-px: each Δ must be a number from {low:+.0f} to {high:+.0f} px at 960 px width "
                f"(the benchmark's search range), not {delta}."
            )


def deltas_at_width(deltas_px: Iterable[float], width_px: int) -> list[int]:
    """ZDP shifts stated at 960 px, scaled to ``width_px`` and rounded to whole px (exact shifts)."""
    return sorted({delta_at_width_px(d, width_px) for d in deltas_px})


def scored_mask(gt_px: np.ndarray, nonoccluded: np.ndarray) -> np.ndarray:
    """Pixels to score: known, non-occluded, and with their match ``x - d`` inside the right view."""
    return np.isfinite(gt_px) & nonoccluded & lands_in_right_view(gt_px)


def score(px: np.ndarray, valid: np.ndarray, gt_px: np.ndarray, scored: np.ndarray) -> dict[str, float]:
    """Error metrics of dense ``px`` against ``gt_px`` over ``scored`` pixels (px; % of scored)."""
    if not scored.any():
        raise ValueError("no pixel to score")
    error = np.abs(px[scored] - gt_px[scored])
    behind_true = gt_px[scored] < BEHIND_THRESHOLD_PX
    behind_predicted = px[scored] < BEHIND_THRESHOLD_PX
    trusted = valid[scored]
    return {
        "epe_px": float(error.mean()),
        "bad1_pct": float(100 * (error > 1).mean()),
        "bad3_pct": float(100 * (error > 3).mean()),
        "behind_true_pct": float(100 * behind_true.mean()),
        "behind_error_pct": float(100 * abs(behind_predicted.mean() - behind_true.mean())),
        "invalid_pct": float(100 * (1 - trusted.mean())),
        "epe_valid_px": float(error[trusted].mean()) if trusted.any() else float("nan"),
        "scored_pct": float(100 * scored.mean()),
    }


@dataclass(frozen=True)
class BenchReport:
    width_px: int
    search_range_px: tuple[float, float]
    deltas_px: list[int]
    results: list[Result]
    machine: str
    temporal: list[TemporalResult] = field(default_factory=list)
    default_matcher: str = DEFAULT_MATCHER

    def matchers(self) -> list[str]:
        return list(dict.fromkeys(r.matcher for r in self.results))

    def pairs(self) -> list[str]:
        return list(dict.fromkeys(r.pair for r in self.results))

    def find(self, matcher: str, pair: str, delta_px: int) -> Result:
        return next(r for r in self.results if (r.matcher, r.pair, r.delta_px) == (matcher, pair, delta_px))


CLIP_SHIFTS_PX = (-16.0, 32.0)
"""ZDP drift of a generated clip, first to last frame, px at 960: across the screen plane, in sub-pixel steps."""


def generated_clip(pair: StereoPair, frames: int, width_px: int) -> list[StereoPair]:
    """A clip with exact signed truth: the right view re-rendered from the left view and its
    (background-filled) ground truth while Δ moves linearly over CLIP_SHIFTS_PX (scaled to ``width_px``)."""
    from comfortkit.groundtruth.synth import render_right_view

    sized = resize_pair(pair, width_px)
    if sized.disparity_px is None:
        raise ValueError(f"pair '{pair.name}' has no ground truth")
    dense = fill_from_background(sized.disparity_px, np.isfinite(sized.disparity_px))
    shifts = np.linspace(*CLIP_SHIFTS_PX, frames) * width_px / REFERENCE_WIDTH_PX
    clip = []
    for shift in shifts:
        truth = dense - np.float32(shift)
        clip.append(StereoPair(sized.name, sized.left, render_right_view(sized.left, truth), truth))
    return clip


def temporal_epe(predictions: list[np.ndarray], truths: list[np.ndarray], scored: list[np.ndarray]) -> float:
    """TEPE (px): mean over consecutive frames of |Δ predicted - Δ true| on pixels scored in both."""
    errors = []
    for t in range(1, len(predictions)):
        both = scored[t] & scored[t - 1]
        change = (predictions[t] - predictions[t - 1]) - (truths[t] - truths[t - 1])
        errors.append(np.abs(change[both]).mean())
    return float(np.mean(errors))


def machine_description() -> str:
    """CPU model, core count and OpenCV version: timings mean nothing without them."""
    import cv2

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {os.cpu_count()} cores, no GPU used, OpenCV {cv2.__version__}, Python {platform.python_version()}"


def load_average() -> str:
    """The 1/5/15-minute load average: other processes inflate wall times on a shared machine."""
    return ", ".join(f"{v:.1f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "n/a"


def build_matcher(name: str, options: dict[str, dict] | None = None) -> Matcher:
    """``create(name)`` with that matcher's entry of ``options``; an option it does not take is a UserError."""
    keywords = (options or {}).get(name, {})
    unknown = [key for key in keywords if name in names() and not accepts(name, key)]
    if unknown:
        raise UserError(f"Matcher '{name}' does not take the options {', '.join(unknown)}.")
    return create(name, **keywords)


def buildable_matchers(options: dict[str, dict] | None = None) -> tuple[list[str], dict[str, str]]:
    """Registered matchers that build with ``options`` (name -> keyword arguments), and why the others do not.

    A matcher that needs something only the user can give (e.g. raft's weights) is left out of
    "all", with its reason, rather than failing the whole run.
    """
    built, skipped = [], {}
    for name in names():
        try:
            build_matcher(name, options)
            built.append(name)
        except UserError as error:
            skipped[name] = str(error)
    return built, skipped


def run_bench(
    pairs: list[StereoPair],
    matcher_names: list[str],
    width_px: int = REFERENCE_WIDTH_PX,
    deltas_px: Iterable[float] = PAPER_DELTAS_PX,
    repeats: int = 1,
    options: dict[str, dict] | None = None,
    clip_frames: int = 0,
    progress: Callable[[str], None] | None = None,
) -> BenchReport:
    """Every matcher on every pair at every Δ (stated at 960 px); ``seconds`` is the fastest of ``repeats`` calls.

    ``options`` maps a matcher name to its keyword arguments (e.g. ``{"raft": {"weights": "x.pth"}}``).
    ``clip_frames`` > 1 adds the temporal EPE on a clip of that many frames generated from each pair.
    """
    scale = width_px / REFERENCE_WIDTH_PX
    search = SearchRange(SEARCH_RANGE_PX[0] * scale, SEARCH_RANGE_PX[1] * scale)
    deltas = deltas_at_width(deltas_px, width_px)
    matchers = {name: build_matcher(name, options) for name in matcher_names}
    load_at_start = load_average()
    results = []
    for pair in pairs:
        if pair.disparity_px is None:
            raise ValueError(f"pair '{pair.name}' has no ground truth")
        sized = resize_pair(pair, width_px)
        assert sized.disparity_px is not None  # resize_pair keeps the ground truth checked above
        nonoccluded = sized.nonoccluded if sized.nonoccluded is not None else visible_mask(sized.disparity_px)
        for delta in deltas:
            shifted = shift_zdp(sized, delta)
            assert shifted.disparity_px is not None  # and so does shift_zdp
            scored = scored_mask(shifted.disparity_px, nonoccluded)
            for name, matcher in matchers.items():
                seconds = cpu_seconds = float("inf")
                for _ in range(max(1, repeats)):
                    start, start_cpu = time.perf_counter(), time.process_time()
                    disparity = matcher.match(shifted.left, shifted.right, search)
                    seconds = min(seconds, time.perf_counter() - start)
                    cpu_seconds = min(cpu_seconds, time.process_time() - start_cpu)
                metrics = score(disparity.px, disparity.valid, shifted.disparity_px, scored)
                results.append(Result(name, pair.name, delta, seconds=seconds, cpu_seconds=cpu_seconds, **metrics))
                if progress:
                    progress(f"{name} on {pair.name} at Δ = {delta:+d} px: EPE {metrics['epe_px']:.2f} px")
    temporal = []
    for pair in pairs if clip_frames > 1 else []:
        clip = generated_clip(pair, clip_frames, width_px)
        truths = [frame.disparity_px for frame in clip if frame.disparity_px is not None]  # every frame has its truth
        clip_scored = [scored_mask(truth, visible_mask(truth)) for truth in truths]
        for name, matcher in matchers.items():
            predictions = [matcher.match(frame.left, frame.right, search).px for frame in clip]
            epe = np.mean([np.abs(p - t)[m].mean() for p, t, m in zip(predictions, truths, clip_scored)])
            temporal.append(
                TemporalResult(name, pair.name, clip_frames, temporal_epe(predictions, truths, clip_scored), float(epe))
            )
            if progress:
                progress(f"{name} on a {clip_frames}-frame clip from {pair.name}: TEPE {temporal[-1].tepe_px:.2f} px")
    machine = f"{machine_description()}; load average {load_at_start} at the start, {load_average()} at the end"
    return BenchReport(width_px, (search.min_px, search.max_px), deltas, results, machine, temporal)


def markdown(report: BenchReport) -> str:
    """EPE per Δ for every matcher and pair, with bad-3, behind-share error, invalid share and time."""
    deltas = report.deltas_px
    header = (
        ["matcher", "pair"]
        + [f"EPE Δ={d:+d} (px)" for d in deltas]
        + ["EPE spread (px)", "bad-1 (%)", "bad-3 (%)", "behind err (pp)", "invalid (%)", "s/pair", "CPU s/pair"]
    )
    lines = [
        f"ZDPShift protocol at {report.width_px} px width, search range "
        f"[{report.search_range_px[0]:g}, {report.search_range_px[1]:g}] px; errors over known, non-occluded "
        f"pixels, dense (a pixel a matcher marks invalid counts with the matcher's own fill; 'invalid' is their "
        f"share); bad-1/bad-3/behind err/invalid are means over Δ; s/pair (wall) and CPU s/pair (all threads) are "
        f"medians over Δ of the fastest call. Machine: {report.machine}. "
        f"Default matcher: `{report.default_matcher}`.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    for matcher in report.matchers():
        for pair in report.pairs():
            rows = [report.find(matcher, pair, d) for d in deltas]
            epe = [r.epe_px for r in rows]
            cells = (
                [matcher, pair]
                + [f"{e:.2f}" for e in epe]
                + [
                    f"{max(epe) - min(epe):.2f}",
                    f"{np.mean([r.bad1_pct for r in rows]):.1f}",
                    f"{np.mean([r.bad3_pct for r in rows]):.1f}",
                    f"{np.mean([r.behind_error_pct for r in rows]):.1f}",
                    f"{np.mean([r.invalid_pct for r in rows]):.1f}",
                    f"{np.median([r.seconds for r in rows]):.3f}",
                    f"{np.median([r.cpu_seconds for r in rows]):.3f}",
                ]
            )
            lines.append("| " + " | ".join(cells) + " |")
    if report.temporal:
        frames = report.temporal[0].frames
        lines += [
            "",
            f"Temporal EPE on {frames}-frame clips rendered from each pair's left view and ground truth, "
            f"Δ drifting from {CLIP_SHIFTS_PX[0]:+g} to {CLIP_SHIFTS_PX[1]:+g} px (at 960 px) in sub-pixel steps:",
            "",
            "| matcher | pair | TEPE (px) | EPE (px) |",
            "|---|---|---|---|",
        ]
        lines += [f"| {t.matcher} | {t.pair} | {t.tepe_px:.3f} | {t.epe_px:.2f} |" for t in report.temporal]
    return "\n".join(lines) + "\n"


def plot_epe(report: BenchReport, path: str | Path) -> None:
    """EPE vs Δ, one panel per pair, one line per matcher, log scale (the paper's Figure 3)."""
    from comfortkit.report.agg import plt

    pairs = report.pairs()
    fig, axes = plt.subplots(1, len(pairs), figsize=(3.6 * len(pairs), 3.4), squeeze=False, sharey=True)
    for ax, pair in zip(axes[0], pairs):
        for matcher in report.matchers():
            epe = [report.find(matcher, pair, d).epe_px for d in report.deltas_px]
            style = "--" if matcher in ("onesided", "reposition") else "-"
            ax.plot(report.deltas_px, epe, style, marker="o", markersize=3, label=matcher)
        ax.set_yscale("log")
        ax.set_title(pair)
        ax.set_xlabel(f"ZDP shift Δ (px at {report.width_px} px)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("EPE (px)")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as temporary:
        fig.savefig(temporary, dpi=120, format="png")
    plt.close(fig)


def write_json(report: BenchReport, path: str | Path) -> None:
    """The report as JSON: settings, machine, ``results`` (one object per matcher, pair, Δ; NaN as null),
    ``default_matcher``.
    """
    payload = {
        "width_px": report.width_px,
        "search_range_px": list(report.search_range_px),
        "deltas_px": report.deltas_px,
        "machine": report.machine,
        "default_matcher": report.default_matcher,
        "temporal": [asdict(t) for t in report.temporal],
        "results": [
            {k: (v if not isinstance(v, float) or np.isfinite(v) else None) for k, v in asdict(r).items()}
            for r in report.results
        ],
    }
    write_text_atomic(path, json.dumps(payload, indent=1, allow_nan=False) + "\n")


BUILTIN_PAIRS = ("motorcycle", "tsukuba", "venus", "teddy")
"""Pairs that need no files: scikit-image's motorcycle and the Middlebury pairs shipped in the package."""


def builtin_pair(name: str) -> StereoPair:
    """One of BUILTIN_PAIRS, with ground truth."""
    from comfortkit.groundtruth.synth import shipped_pair
    from comfortkit.io.pairs import motorcycle

    if name not in BUILTIN_PAIRS:
        raise UserError(f"Unknown built-in pair '{name}'; choose one of: {', '.join(BUILTIN_PAIRS)}.")
    return motorcycle() if name == "motorcycle" else shipped_pair(name)
