"""Report pictures (matplotlib, Agg): the whole-video depth script and one sheet per shot.

Colours: red = in front of the screen (d > 0), blue = behind (d < 0), as in depth scripts.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import TwoSlopeNorm  # noqa: E402

from comfortkit.comfort.frame_stats import HISTOGRAM_EDGES_PCT  # noqa: E402
from comfortkit.comfort.scoring import ShotScore  # noqa: E402
from comfortkit.pipeline import Analysis  # noqa: E402
from comfortkit.report.qc_plots import draw_qc_panel, draw_qc_strip, sheet_figure  # noqa: E402
from comfortkit.writing import atomic_path, remove_stale_temporaries  # noqa: E402

FRONT_COLOUR, BEHIND_COLOUR = "#d62728", "#1f77b4"
VERDICT_COLOURS = {"ok": "#2ca02c", "warn": "#ff7f0e", "fail": "#d62728"}


def draw_depth_band(ax, time_s, p1_pct, p50_pct, p99_pct, end_s: float) -> None:
    """The p1–p99 band (red part in front, blue part behind) and the median, as steps: each
    analysed value holds until the next one, the last one to ``end_s``."""
    t = np.append(time_s, end_s)
    p1, p50, p99 = (np.append(v, v[-1:]) for v in (np.asarray(p1_pct), np.asarray(p50_pct), np.asarray(p99_pct)))
    ax.fill_between(t, np.maximum(p1, 0), np.maximum(p99, 0), color=FRONT_COLOUR, alpha=0.35, step="post", label="p1–p99 in front")
    ax.fill_between(t, np.minimum(p1, 0), np.minimum(p99, 0), color=BEHIND_COLOUR, alpha=0.35, step="post", label="p1–p99 behind")
    ax.step(t, p50, where="post", color="black", linewidth=1, label="median (p50)")


def _budget_lines(ax, analysis: Analysis, horizontal: bool = True) -> None:
    """Budget limits and divergence as lines at their %W values."""
    limits = analysis.limits
    line = ax.axhline if horizontal else ax.axvline
    line(0.0, color="black", linewidth=0.8)
    if math.isfinite(limits.front_max_pct):
        line(limits.front_max_pct, color=FRONT_COLOUR, linestyle="--", linewidth=1, label=f"{limits.rule} front {limits.front_max_pct:.2f} %W")
    if math.isfinite(limits.behind_max_pct):
        line(-limits.behind_max_pct, color=BEHIND_COLOUR, linestyle="--", linewidth=1, label=f"{limits.rule} behind {limits.behind_max_pct:.2f} %W")
    line(-analysis.display.divergence_pct, color="purple", linestyle=":", linewidth=1,
         label=f"divergence {analysis.display.divergence_pct:.2f} %W")


def _save(figure, path: Path) -> Path:
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=110, format="png")
    plt.close(figure)
    return path


def depth_script(analysis: Analysis, path: Path) -> Path:
    """p1-p99 band over time (red in front, blue behind), p50, budget lines, cuts, shot verdicts."""
    table = analysis.frames
    fps = analysis.source.info.fps
    end_s = analysis.frame_count / fps
    figure, ax = plt.subplots(figsize=(12, 4.5), layout="constrained")
    draw_depth_band(ax, table.time_s, table.disp_p1_pct, table.disp_p50_pct, table.disp_p99_pct, end_s)
    for n, (first, last) in enumerate(analysis.missing_frames):
        ax.axvspan(first / fps, (last + 1) / fps, color="gray", alpha=0.3, hatch="//", label=None if n else "not decodable")
    _budget_lines(ax, analysis)
    top = ax.get_ylim()[1]
    for shot in analysis.shots:
        if shot.shot > 1:
            ax.axvline(shot.start_frame / fps, color="gray", linewidth=0.8)
        ax.axvspan(shot.start_s, shot.end_s, ymin=0.97, ymax=1.0, color=VERDICT_COLOURS[shot.verdict])
        ax.text((shot.start_s + shot.end_s) / 2, top, f"shot {shot.shot}", ha="center", va="top", fontsize=7)
    ax.set_xlim(0, end_s)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("disparity (%W)   + in front / − behind")
    ax.set_title(f"Depth script (strips: shot verdict, then QC verdict, ok/warn/fail): {analysis.source.info.path.name} on {analysis.display.describe()} — budget {analysis.limits.rule}")
    ax.legend(loc="lower left", fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    draw_qc_strip(ax, analysis)
    return _save(figure, path)


def shot_sheet(analysis: Analysis, shot: ShotScore, path: Path) -> Path:
    """Histogram against the budget, the worst frame with a signed disparity map, parallax over time."""
    figure, (hist_ax, image_ax, time_ax), qc_cell = sheet_figure(analysis)
    frames = analysis.frames.rows(shot.start_frame, shot.end_frame)
    centres = (HISTOGRAM_EDGES_PCT[:-1] + HISTOGRAM_EDGES_PCT[1:]) / 2
    if len(frames):
        counts = np.sum(frames.histograms, axis=0).astype(np.float64)
        # Pool the 0.02 %W bins into 0.1 %W bars for readability.
        coarse = counts.reshape(-1, 5).sum(axis=1)
        x = centres.reshape(-1, 5).mean(axis=1)
        shown = (x > shot.disp_p1_pct - 1.5) & (x < shot.disp_p99_pct + 1.5) if math.isfinite(shot.disp_p1_pct) else coarse > 0
        share = coarse / max(1.0, coarse.sum()) * 100
        hist_ax.bar(x[shown], share[shown], width=0.1, color=np.where(x[shown] > 0, FRONT_COLOUR, BEHIND_COLOUR))
    _budget_lines(hist_ax, analysis, horizontal=False)
    if math.isfinite(shot.disp_p1_pct):
        limits = analysis.limits
        near_limits = [v for v in (limits.front_max_pct, -limits.behind_max_pct) if math.isfinite(v)]
        hist_ax.set_xlim(min([shot.disp_p1_pct, *near_limits]) - 1.0, max([shot.disp_p99_pct, *near_limits]) + 1.0)
    for value, name in ((shot.disp_p1_pct, "p1"), (shot.disp_p99_pct, "p99")):
        if math.isfinite(value):
            hist_ax.axvline(value, color="black", linestyle="-.", linewidth=0.8)
            hist_ax.text(value, hist_ax.get_ylim()[1] * 0.95, name, fontsize=7, ha="center")
    hist_ax.set_xlabel("disparity (%W)   + in front / − behind")
    hist_ax.set_ylabel("pixels (%)")
    hist_ax.set_title(f"Shot {shot.shot}: {shot.verdict.upper()}", color=VERDICT_COLOURS[shot.verdict])
    hist_ax.legend(fontsize=6, loc="upper left")

    preview = analysis.cache.load_preview(shot.worst_frame)
    if preview is not None:
        thumbnail, disparity = preview
        image_ax.imshow(thumbnail)
        finite = np.abs(disparity[np.isfinite(disparity)])
        limit = max(0.5, float(np.percentile(finite, 99))) if finite.size else 1.0  # robust colour range
        overlay = image_ax.imshow(np.ma.masked_invalid(disparity), cmap="RdBu_r", norm=TwoSlopeNorm(0.0, -limit, limit), alpha=0.6)
        figure.colorbar(overlay, ax=image_ax, fraction=0.035, label="disparity (%W)")
    image_ax.set_title(f"worst frame {shot.worst_frame} (red in front, blue behind)", fontsize=9)
    image_ax.axis("off")

    if len(frames):
        display = analysis.display
        time_ax.plot(frames.time_s, frames.angle_p99_deg, color=FRONT_COLOUR, marker=".", label="p99 angle")
        time_ax.plot(frames.time_s, frames.angle_p1_deg, color=BEHIND_COLOUR, marker=".", label="p1 angle")
        limits = analysis.limits
        for pct, colour in ((limits.front_max_pct, FRONT_COLOUR), (-limits.behind_max_pct, BEHIND_COLOUR)):
            if math.isfinite(pct):
                time_ax.axhline(float(display.parallax_angle_deg(pct)), color=colour, linestyle="--", linewidth=1)
        time_ax.axhline(0, color="black", linewidth=0.8)
    time_ax.set_xlabel("time (s)")
    time_ax.set_ylabel("parallax angle (deg)")
    time_ax.set_title(f"frames {shot.start_frame}–{shot.end_frame} ({shot.start_s:.2f}–{shot.end_s:.2f} s)", fontsize=9)
    time_ax.legend(fontsize=7)
    time_ax.grid(alpha=0.3)
    reasons = "\n".join(shot.reasons) if shot.reasons else "within budget"
    figure.suptitle(reasons, fontsize=8, x=0.01, ha="left")
    if qc_cell is not None:
        draw_qc_panel(figure, qc_cell, analysis, shot)
    return _save(figure, path)


def write_plots(analysis: Analysis, report_dir: Path, on_shot=None) -> list[Path]:
    """depth_script.png and one shot_NNN.png per shot; shot sheets of an earlier run beyond them are removed."""
    paths = [depth_script(analysis, report_dir / "depth_script.png")]
    for shot in analysis.shots:
        paths.append(shot_sheet(analysis, shot, report_dir / f"shot_{shot.shot:03d}.png"))
        if on_shot:
            on_shot()
    for stale in set(report_dir.glob("shot_[0-9][0-9][0-9].png")) - set(paths):
        stale.unlink(missing_ok=True)
        remove_stale_temporaries(stale)
    return paths
