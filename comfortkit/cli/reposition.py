"""`comfort reposition`: a smooth per-shot ZDP shift from a recipe, re-rendered as packed stereo and anaglyph."""

from __future__ import annotations

import os
from pathlib import Path

import typer
from rich.table import Table

from comfortkit.choices import spelled_out
from comfortkit.cli.common import read_cuts, warn_about_input, warn_decode_problems
from comfortkit.cli.options import (
    OUTPUTS,
    AnalysisFpsOption,
    CacheDirOption,
    CutsOption,
    CutThresholdOption,
    LayoutOption,
    MatcherOption,
    RightOption,
    SamplingOption,
    SwapEyesOption,
    WeightsOption,
    WidthOption,
)
from comfortkit.io.layout import PACKINGS
from comfortkit.render.anaglyph_methods import METHODS
from comfortkit.runtime.console import console, listing, progress_bar

STATUS_STYLES = {"inside": "green", "outside": "yellow", "infeasible": "bold red"}


RECIPE = "Recipe"
ENCODING = "Video encoding"


def reposition(
    input: Path = typer.Argument(
        ..., metavar="FILE", help="Stereo video (the left eye's file with --right).", show_default=False
    ),
    right: Path | None = RightOption,
    layout: str = LayoutOption,
    swap_eyes: bool = SwapEyesOption,
    recipe: str = typer.Option(
        "tv-sky",
        "--recipe",
        "-r",
        metavar="NAME",
        help="Recipe (see `comfort recipes`) or a .toml file: display, budget, placement, render.",
        rich_help_panel=RECIPE,
    ),
    matcher: str = MatcherOption,
    weights: Path | None = WeightsOption,
    analysis_fps: float = AnalysisFpsOption,
    sampling: str = SamplingOption,
    width: int = WidthOption,
    cuts: Path | None = CutsOption,
    cut_threshold: float = CutThresholdOption,
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        metavar="DIR",
        help="Output folder (default: ./<input stem>.reposition).",
        rich_help_panel=OUTPUTS,
    ),
    dry_run: bool = typer.Option(
        False,
        "--dry-run",
        help="Write only the trajectory (zdp.csv) and the report, no video.",
        rich_help_panel=OUTPUTS,
    ),
    out_layout: str | None = typer.Option(
        None,
        "--out-layout",
        metavar="NAME",
        help=f"{spelled_out(PACKINGS)} (default: the input's packing; sbs for two files).",
        rich_help_panel=OUTPUTS,
    ),
    anaglyph_method: str | None = typer.Option(
        None,
        "--anaglyph",
        metavar="METHOD",
        help=f"{spelled_out([*METHODS, 'none'])} (no anaglyph); default: the recipe's.",
        rich_help_panel=OUTPUTS,
    ),
    container: str | None = typer.Option(
        None,
        "--container",
        metavar="FORMAT",
        help="mp4 or mkv (default: mkv for a Matroska input, else mp4).",
        rich_help_panel=OUTPUTS,
    ),
    no_subtitles: bool = typer.Option(
        False,
        "--no-subtitles",
        help="Leave the input's subtitle streams out (with a warning).",
        rich_help_panel=OUTPUTS,
    ),
    subtitle_file: Path | None = typer.Option(
        None,
        "--subtitles",
        metavar="FILE",
        help="Subtitles (as `comfort subtitles` reads them) whose depth moves with the shift: writes "
        "subtitles.ttml, subtitles_dcdm.xml, subtitles.ofs and cues.csv.",
        show_default=False,
        rich_help_panel=OUTPUTS,
    ),
    codec: str | None = typer.Option(
        None, "--codec", help="Video encoder (default: the recipe's, libx264).", rich_help_panel=ENCODING
    ),
    crf: int | None = typer.Option(
        None,
        "--crf",
        help="Constant rate factor, lower = better (default: the recipe's, 18).",
        rich_help_panel=ENCODING,
    ),
    preset: str | None = typer.Option(
        None,
        "--preset",
        help="Encoder preset, e.g. veryfast, medium (default: the recipe's).",
        rich_help_panel=ENCODING,
    ),
    cache_dir: Path | None = CacheDirOption,
) -> None:
    """Re-position the zero-disparity plane shot by shot so that every frame fits the recipe's comfort budget.

    The shift Δ (px at the per-eye width; d_new = d_old − Δ, Δ > 0 pushes the scene behind the screen)
    is smooth within shots, speed-limited and held to a depth jump at cuts. Writes zdp.csv,
    report/zdp_shots.csv, report/zdp_depth_script.png, report/index.html, report/shots.otio, report/markers.edl,
    report/zdp_nuke.csv and, unless --dry-run, <stem>.sbs.mp4 and
    <stem>.anaglyph.mp4 (.mkv with --container mkv) with the input's audio and subtitles.
    """
    from comfortkit.io.output_settings import (  # PyAV: loaded only when the command runs
        dropped_subtitles,
        output_warnings,
    )
    from comfortkit.repositioning.run import prepare_reposition

    job = prepare_reposition(
        input,
        recipe,
        out,
        dry_run=dry_run,
        out_layout=out_layout,
        codec=codec,
        crf=crf,
        preset=preset,
        anaglyph=anaglyph_method,
        container=container,
        subtitles=not no_subtitles,
        cuts=lambda source: read_cuts(cuts, source),
        subtitle_file=subtitle_file,
        matcher=matcher,
        matcher_weights=weights,
        layout=layout,
        right=right,
        swap_eyes=swap_eyes,
        analysis_fps=analysis_fps,
        sampling=sampling,
        matching_width_px=width,
        cut_threshold=cut_threshold,
        cache_root=cache_dir,
    )
    from comfortkit.report.zdp_files import shot_rows  # matplotlib: once every setting has been checked

    with progress_bar() as bar:
        task = bar.add_task("decoding frames", total=None)  # counts decoded frames, not matched ones
        analysis = job.analyse(on_frame=lambda done, total: bar.update(task, completed=done, total=total))
    warn_about_input(analysis)
    plan = job.plan(analysis)
    if job.writes_video:
        if dropped := dropped_subtitles(input, job.output):
            console.print(
                f"[yellow]warning:[/] {dropped} subtitle stream(s) of the input are left out (--no-subtitles)"
            )
        for warning in output_warnings(
            input, job.encode, job.output, same_packing=job.packed_layout == job.source.layout
        ):
            console.print(f"[yellow]warning:[/] {warning}")
        with progress_bar() as bar:
            task = bar.add_task("rendering", total=analysis.frame_count)
            rendered, result = job.render(plan, on_frame=lambda done: bar.update(task, completed=done))
    else:
        if plan.corrections and not job.dry_run:
            console.print(
                "[yellow]warning:[/] the recipe's eye corrections (correct.*) are applied to videos only, not to photos"
            )
        rendered, result = job.render(plan)
    written = plan.written + rendered
    if result is not None and (result.decode_errors, result.missing_frames) != (
        analysis.decode_errors,
        analysis.missing_frames,
    ):
        warn_decode_problems(result.decode_errors, result.missing_frames)  # the second decode pass fared differently
    listing.print(_shot_table(shot_rows(plan.trajectory, job.recipe.limits), plan.title))
    console.print(f"Wrote {len(written)} files to {job.out_dir}{os.sep}")


def _shot_table(rows: list[dict], title: str) -> Table:
    table = Table(title=title)
    for column in (
        "shot",
        "frames",
        "Δ %W",
        "max speed %W/s",
        "p1..p99 before %W",
        "p1..p99 after %W",
        "before",
        "after",
    ):
        table.add_column(column)

    def status(verdict: str) -> str:
        return f"[{STATUS_STYLES.get(verdict, 'white')}]{verdict}[/]"

    for r in rows:
        table.add_row(
            str(r["shot"]),
            f"{r['start_frame']}–{r['end_frame']}",
            f"{r['shift_min_pct']:+.2f}..{r['shift_max_pct']:+.2f}",
            f"{r['max_speed_pct_per_s']:.2f}",
            f"{r['disp_p1_pct_before']:+.2f}..{r['disp_p99_pct_before']:+.2f}",
            f"{r['disp_p1_pct_after']:+.2f}..{r['disp_p99_pct_after']:+.2f}",
            status(r["status_before"]),
            status(r["status_after"]),
        )
    return table
