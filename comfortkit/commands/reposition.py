"""`comfort reposition`: a smooth per-shot ZDP shift from a recipe, re-rendered as packed stereo and anaglyph."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

import typer
from rich.markup import escape
from rich.table import Table

from comfortkit.commands.analyze import analyze_with_progress, ensure_writable_folder
from comfortkit.commands.options import (AnalysisFpsOption, CacheDirOption, CutsOption, CutThresholdOption, LayoutOption,
                                         MatcherOption, RightOption, SwapEyesOption, WeightsOption, WidthOption)
from comfortkit.console import console, progress_bar
from comfortkit.errors import UserError
from comfortkit.io.layout import LAYOUTS, layout_by_name
from comfortkit.pipeline import AnalysisSettings
from comfortkit.recipe import load_recipe
from comfortkit.render.anaglyph import METHODS
from comfortkit.render.plan import render_plan
from comfortkit.render.rerender import rerender
from comfortkit.report.reposition import shot_rows, write_zdp_outputs

STATUS_STYLES = {"inside": "green", "outside": "yellow", "infeasible": "bold red"}


def reposition(
    input: Path = typer.Argument(..., help="Stereo video (the left eye's file with --right).", show_default=False),
    recipe: str = typer.Option("tv-sky", "--recipe", "-r", help="Recipe name (see `comfort recipes`) or path to a .toml file."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Output folder (default: ./<input stem>.reposition)."),
    dry_run: bool = typer.Option(False, "--dry-run", help="Write only the trajectory (zdp.csv) and the report, no video."),
    layout: str = LayoutOption,
    out_layout: Optional[str] = typer.Option(None, "--out-layout", help="Packing of <stem>.sbs.mp4: sbs, hsbs, tab or htab (default: the input's; sbs for two files)."),
    right: Optional[Path] = RightOption,
    swap_eyes: bool = SwapEyesOption,
    codec: Optional[str] = typer.Option(None, "--codec", help="Video encoder (default: the recipe's, libx264)."),
    crf: Optional[int] = typer.Option(None, "--crf", help="Constant rate factor, lower = better (default: the recipe's, 18)."),
    preset: Optional[str] = typer.Option(None, "--preset", help="Encoder preset, e.g. veryfast, medium (default: the recipe's)."),
    anaglyph_method: Optional[str] = typer.Option(None, "--anaglyph", help="Anaglyph method (default: the recipe's, dubois); 'none' skips the anaglyph."),
    matcher: str = MatcherOption,
    weights: Optional[Path] = WeightsOption,
    analysis_fps: float = AnalysisFpsOption,
    width: int = WidthOption,
    cuts: Optional[Path] = CutsOption,
    cut_threshold: float = CutThresholdOption,
    cache_dir: Optional[Path] = CacheDirOption,
) -> None:
    """Re-position the zero-disparity plane shot by shot so that every frame fits the recipe's comfort budget.

    The shift Δ (px at the per-eye width; d_new = d_old − Δ, Δ > 0 pushes the scene behind the screen)
    is smooth within shots, speed-limited and held to a depth jump at cuts. Writes zdp.csv,
    report/zdp_shots.csv, report/zdp_depth_script.png and, unless --dry-run, <stem>.sbs.mp4 and
    <stem>.anaglyph.mp4 with the input's audio and subtitles.
    """
    chosen = load_recipe(recipe)
    encode = chosen.encode_settings(codec, crf, preset)
    method = anaglyph_method or chosen["render.anaglyph"]
    if method != "none" and method not in METHODS:
        raise UserError(f"Unknown anaglyph method '{method}'; choose none or one of: {', '.join(METHODS)}.")
    if out_layout is not None and layout_by_name(out_layout).name == "two-files":
        raise UserError("--out-layout must be a packing of both eyes in one frame: sbs, hsbs, tab or htab.")
    out_dir = out or Path(f"{input.stem}.reposition")
    ensure_writable_folder(out_dir)
    settings = AnalysisSettings(display=chosen.display, budget=chosen["budget.rule"], matcher=matcher, matcher_weights=weights,
                                layout=layout, right=right, swap_eyes=swap_eyes, analysis_fps=analysis_fps,
                                matching_width_px=width, cuts_file=cuts, cut_threshold=cut_threshold, cache_root=cache_dir,
                                qc_limits=chosen.qc_limits)
    with progress_bar() as bar:
        analysis = analyze_with_progress(input, settings, bar)
    source = analysis.source
    packed = layout_by_name(out_layout) if out_layout else (LAYOUTS["sbs"] if source.layout.name == "two-files" else source.layout)
    plan, frame_plan, _ = render_plan(analysis, chosen)
    limits = chosen.limits
    title = f"ZDP plan: {source.info.path.name} · recipe {chosen.name} · {chosen.display.describe()} · budget {limits.rule}"
    written = write_zdp_outputs(plan, limits, title, out_dir)
    if not dry_run:
        stem = input.stem
        with progress_bar() as bar:
            task = bar.add_task("rendering", total=analysis.frame_count)
            result = rerender(source, frame_plan, out_dir / f"{stem}.sbs.mp4", packed,
                              None if method == "none" else out_dir / f"{stem}.anaglyph.mp4", method, encode,
                              on_frame=lambda done: bar.update(task, completed=done))
        written += result.outputs
        for error in result.decode_errors:
            console.print(f"[yellow]warning:[/] {escape(error)}")
    console.print(_shot_table(shot_rows(plan, limits), title))
    console.print(f"Wrote {len(written)} files to {out_dir}{os.sep}")


def _shot_table(rows: list[dict], title: str) -> Table:
    table = Table(title=title)
    for column in ("shot", "frames", "Δ %W", "max speed %W/s", "p1..p99 before %W", "p1..p99 after %W", "before", "after"):
        table.add_column(column)
    for r in rows:
        status = lambda key: f"[{STATUS_STYLES.get(r[key], 'white')}]{r[key]}[/]"  # noqa: E731
        table.add_row(str(r["shot"]), f"{r['start_frame']}–{r['end_frame']}", f"{r['shift_min_pct']:+.2f}..{r['shift_max_pct']:+.2f}",
                      f"{r['max_speed_pct_per_s']:.2f}", f"{r['disp_p1_pct_before']:+.2f}..{r['disp_p99_pct_before']:+.2f}",
                      f"{r['disp_p1_pct_after']:+.2f}..{r['disp_p99_pct_after']:+.2f}", status("status_before"), status("status_after"))
    return table
