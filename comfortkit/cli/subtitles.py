"""`comfort subtitles`: each cue's depth from the picture under it (or the depth it has, checked), written as IMSC 1.1,
D-Cinema and Blu-ray 3D depth, with a report; burned into both eyes on request."""

from __future__ import annotations

import os
from pathlib import Path

import typer
from rich.markup import escape
from rich.table import Table

from comfortkit import constants
from comfortkit.cli.analyze import VERDICT_STYLES
from comfortkit.cli.common import read_cuts, warn_about_input
from comfortkit.cli.options import (
    OUTPUTS,
    AnalysisFpsOption,
    BudgetOption,
    CacheDirOption,
    CutsOption,
    CutThresholdOption,
    DisplayOption,
    EyeSeparationOption,
    LayoutOption,
    MatcherOption,
    RightOption,
    SamplingOption,
    ScreenWidthOption,
    SwapEyesOption,
    ViewingDistanceOption,
    WeightsOption,
    WidthOption,
)
from comfortkit.runtime.console import console, listing, progress_bar

PLACEMENT = "Placement"


def subtitles(
    input: Path = typer.Argument(
        ..., metavar="FILM", help="Stereo video (the left eye's with --right).", show_default=False
    ),
    subtitles: Path = typer.Argument(
        ...,
        metavar="SUBS",
        help="Subtitles: .srt, .vtt, .ass/.ssa, .ttml/.xml (IMSC) or D-Cinema .xml.",
        show_default=False,
    ),
    right: Path | None = RightOption,
    layout: str = LayoutOption,
    swap_eyes: bool = SwapEyesOption,
    display: str = DisplayOption,
    screen_width_m: float | None = ScreenWidthOption,
    viewing_distance_m: float | None = ViewingDistanceOption,
    eye_separation_m: float | None = EyeSeparationOption,
    budget: str = BudgetOption,
    margin_pct: float = typer.Option(
        constants.SUBTITLE_MARGIN_PCT,
        "--margin-pct",
        help="How far (%W) a cue sits in front of the picture in its box (house default).",
        rich_help_panel=PLACEMENT,
    ),
    max_cue_jump_pct: float = typer.Option(
        constants.MAX_CUE_JUMP_PCT,
        "--max-cue-jump-pct",
        help="Largest depth change (%W) between cues under 0.5 s apart, unless the picture forces more.",
        rich_help_panel=PLACEMENT,
    ),
    move_cues: bool = typer.Option(
        False,
        "--move-cues",
        help="Move a cue whose picture is in front of the budget to the top, where it fits.",
        rich_help_panel=PLACEMENT,
    ),
    depth: Path | None = typer.Option(
        None,
        "--depth",
        metavar="FILE",
        help="A Blu-ray 3D-plane (.ofs) file giving the cues' depth, to check.",
        show_default=False,
        rich_help_panel=PLACEMENT,
    ),
    place_anew: bool = typer.Option(
        False,
        "--place",
        help="Place every cue anew, even where the file gives a depth (else it is checked).",
        rich_help_panel=PLACEMENT,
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
        help="Output folder (default: ./<film stem>.subtitles).",
        rich_help_panel=OUTPUTS,
    ),
    burn: bool = typer.Option(
        False,
        "--burn",
        help="Also write <stem>.subtitled.mp4: the cues burned into both eyes at their depth.",
        rich_help_panel=OUTPUTS,
    ),
    container: str | None = typer.Option(
        None,
        "--container",
        metavar="FORMAT",
        help="mp4 or mkv for --burn (default: mkv for a Matroska input).",
        show_default=False,
        rich_help_panel=OUTPUTS,
    ),
    cache_dir: Path | None = CacheDirOption,
) -> None:
    """Give every subtitle cue a depth in front of the picture it covers, within the comfort budget.

    Every frame a cue is on is matched; the cue goes --margin-pct in front of the p99 disparity in its box (or the
    depth the file gives it is checked: a picture in front of it is a depth conflict). Writes subtitles.ttml (IMSC
    1.1, tts:disparity), subtitles_dcdm.xml (SMPTE ST 428-7, Zposition), subtitles.ofs (Blu-ray 3D plane), cues.csv
    and report/ (index.html with a subtitle lane, shots.otio with cue markers) to --out.
    """
    from comfortkit.display import display_from_options
    from comfortkit.subtitling.run import prepare_subtitles

    job = prepare_subtitles(
        input,
        subtitles,
        out,
        margin_pct=margin_pct,
        max_cue_jump_pct=max_cue_jump_pct,
        move_cues=move_cues,
        depth=depth,
        place_anew=place_anew,
        burn=burn,
        container=container,
        cuts=lambda source: read_cuts(cuts, source),
        display=display_from_options(display, screen_width_m, viewing_distance_m, eye_separation_m),
        budget=budget,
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
    console.print(
        f"{escape(str(subtitles))}: {len(job.subtitles.cues)} cues ({job.subtitles.format}); "
        + ("checking the depth they carry" if job.check_depth else "placing them in depth")
    )
    with progress_bar() as bar:
        task = bar.add_task("decoding frames", total=None)
        analysis = job.analyse(on_frame=lambda done, total: bar.update(task, completed=done, total=total))
        cues = bar.add_task("matching the frames under the cues", total=None)
        placed = job.place(analysis, on_frame=lambda done, total: bar.update(cues, completed=done, total=total))
        rows, written = job.write(analysis, placed)
        if burn:
            rendering = bar.add_task("burning in", total=analysis.frame_count)
            written.append(job.render(placed, analysis.frame_count, lambda done: bar.update(rendering, completed=done)))
    warn_about_input(analysis)
    for warning in job.warnings:
        console.print(f"[yellow]warning:[/] {escape(warning)}")
    listing.print(_cue_table(rows, "checked" if job.check_depth else "placed"))
    for row in rows:
        if row["reasons"]:
            listing.print(f"  cue {row['cue']}.{row['part']}: {escape(row['reasons'])}", highlight=False)
    console.print(f"Wrote {len(written)} files to {job.out_dir}{os.sep}")


def _cue_table(rows: list[dict], how: str) -> Table:
    table = Table(title=f"Subtitle depth ({how}), %W: + in front of the screen")
    for column in ("cue", "time s", "scene front", "cue", "margin", "verdict"):
        table.add_column(column, no_wrap=True)
    for row in rows:
        table.add_row(
            f"{row['cue']}.{row['part']}",
            f"{row['start_s']:.2f}–{row['end_s']:.2f}",
            f"{row['scene_front_pct']:+.2f}",
            f"{row['disparity_pct']:+.2f}",
            f"{row['margin_pct']:+.2f}",
            f"[{VERDICT_STYLES[row['verdict']]}]{row['verdict']}[/]",
        )
    return table
