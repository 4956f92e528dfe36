"""`comfort analyze`: signed disparity, per-shot comfort scores and reports for a stereo video."""

from __future__ import annotations

import os
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer
from rich.markup import escape
from rich.table import Table

from comfortkit.commands.options import (AnalysisFpsOption, BudgetOption, CacheDirOption, CutsOption, CutThresholdOption,
                                         DisplayOption, EyeSeparationOption, LayoutOption, MatcherOption, RightOption,
                                         ScreenWidthOption, SwapEyesOption, ViewingDistanceOption, WeightsOption, WidthOption)
from comfortkit.console import console, listing, progress_bar
from comfortkit.errors import UserError
from comfortkit.qc.limits import QCLimits

if TYPE_CHECKING:
    from comfortkit.io.video import StereoSource
    from comfortkit.pipeline import Analysis, AnalysisSettings

VERDICT_STYLES = {"ok": "green", "warn": "yellow", "fail": "bold red"}


def ensure_writable_folder(folder: Path, option: str = "--out") -> None:
    """Create ``folder`` if needed and prove a file can be written there, or say why not (naming ``option``)."""
    if folder.exists() and not folder.is_dir():
        raise UserError(f"The output folder '{folder}' is a file; choose another with {option}.")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-test-"):
            pass
    except OSError as error:
        raise UserError(f"Cannot write to the output folder '{folder}' ({error.strerror or error}); choose another with {option}.") from None


def read_cuts(path: Optional[Path], source: StereoSource | None) -> Optional[tuple[int, ...]]:
    """The --cuts file's cut frames, read before anything is decoded (an edit's timecodes mapped with the
    opened ``source``'s rate and start timecode); None without --cuts."""
    from comfortkit.shots import read_cut_list
    from comfortkit.timecode import Clock

    if path is None:
        return None
    clock = Clock.of_file(source.info.fps, source.info.timecode) if source is not None else None
    return tuple(read_cut_list(path, clock))


def analyze_with_progress(input: Path, settings: AnalysisSettings, bar, source: StereoSource | None = None) -> Analysis:
    """``pipeline.analyze`` (of the opened ``source`` if given) with a task on the rich progress ``bar``."""
    from comfortkit.pipeline import analyze as run_analysis

    task = bar.add_task("analysing", total=None)
    return run_analysis(input, settings, on_frame=lambda done, total: bar.update(task, completed=done, total=total), source=source)


def warn_about_input(analysis: Analysis) -> None:
    """Warnings on the input: stereo metadata the pictures contradict, decode errors, missing frames, cut-list problems."""
    if analysis.source.layout_warning:
        console.print(f"[yellow]warning:[/] {escape(analysis.source.layout_warning)}")
    warn_decode_problems(analysis.decode_errors + analysis.warnings, analysis.missing_frames)


def warn_decode_problems(errors: list[str], missing_frames: list[tuple[int, int]]) -> None:
    """Decode errors and the frame ranges that never decoded, as warnings."""
    for error in errors:
        console.print(f"[yellow]warning:[/] {escape(error)}")
    for first, last in missing_frames:
        console.print(f"[yellow]warning:[/] frames {first}–{last} could not be decoded and are missing from the analysis")


def analyze(
    input: Optional[Path] = typer.Argument(None, help="Stereo video (left eye's file with --right).", show_default=False),
    sample: bool = typer.Option(False, "--sample", help="Analyse a built-in half-SBS clip rendered from the shipped Middlebury pairs."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Output folder (default: ./<input stem>.comfort)."),
    right: Optional[Path] = RightOption,
    layout: str = LayoutOption,
    swap_eyes: bool = SwapEyesOption,
    display: str = DisplayOption,
    screen_width_m: Optional[float] = ScreenWidthOption,
    viewing_distance_m: Optional[float] = ViewingDistanceOption,
    eye_separation_m: Optional[float] = EyeSeparationOption,
    budget: str = BudgetOption,
    matcher: str = MatcherOption,
    weights: Optional[Path] = WeightsOption,
    analysis_fps: float = AnalysisFpsOption,
    width: int = WidthOption,
    cuts: Optional[Path] = CutsOption,
    cut_threshold: float = CutThresholdOption,
    max_jump_pct: float = typer.Option(2.0, "--max-jump-pct", help="Median-disparity change at a cut (%W) above which a shot is flagged."),
    cache_dir: Optional[Path] = CacheDirOption,
    fail_on: str = typer.Option("never", "--fail-on", help="Exit with status 3 if any shot is at least this bad: warn, fail or never."),
    no_qc: bool = typer.Option(False, "--no-qc", help="Skip the between-the-eyes QC (vertical offset, roll, scale, colour, eye order, not-3D, eye delay)."),
    qc_limit: list[str] = typer.Option([], "--qc-limit", help=f"Override a QC limit, NAME=VALUE (repeatable): {', '.join(QCLimits.names())}.", show_default=False),
) -> None:
    """Measure how far each shot comes in front of and goes behind the screen, and score it against a budget.

    Disparity is signed, d = x_L - x_R (+ in front), in %W of the per-eye width; angles in degrees
    for the chosen display. Writes frames.csv, shots.csv, summary.json, report/*.png, report/index.html and
    report/shots.otio + report/markers.edl (for the editor) to --out.
    """
    from comfortkit.cache import prepare_cache_root  # numpy, OpenCV, PyAV: loaded only when the command runs
    from comfortkit.comfort.scoring import VERDICTS, worst_verdict
    from comfortkit.geometry import display_from_options
    from comfortkit.io.video import open_stereo
    from comfortkit.pipeline import AnalysisSettings

    if fail_on not in ("never", "warn", "fail"):
        raise UserError(f"--fail-on must be warn, fail or never, not '{fail_on}'.")
    if sample == (input is not None):
        raise UserError("Give one input video, or --sample for the built-in clip.")
    qc_limits = QCLimits().overridden(qc_limit)
    target = display_from_options(display, screen_width_m, viewing_distance_m, eye_separation_m)
    settings = AnalysisSettings(display=target, budget=budget, matcher=matcher, matcher_weights=weights, layout=layout, right=right, swap_eyes=swap_eyes,
                                analysis_fps=analysis_fps, matching_width_px=width, cut_threshold=cut_threshold,
                                max_jump_pct=max_jump_pct, cache_root=cache_dir, qc=not no_qc, qc_limits=qc_limits)
    stem = "sample" if sample else input.stem
    out_dir = out or Path(f"{stem}.comfort")
    source = None if sample else open_stereo(input, layout, right, swap_eyes)  # before the output folder exists
    settings = replace(settings, cut_frames=read_cuts(cuts, source))
    prepare_cache_root(settings.cache_root)
    ensure_writable_folder(out_dir)
    from comfortkit.editorial import write_editorial
    from comfortkit.report.html import write_html_report
    from comfortkit.report.plots import write_plots  # matplotlib: once every setting has been checked
    from comfortkit.report.tables import write_summary, write_tables
    from comfortkit.synth import SAMPLE_SHOTS, generate_clip

    if sample:
        console.print("Rendering the sample clip (tsukuba, venus, teddy; exact ground truth)…")
        input = generate_clip(out_dir / "sample_hsbs.mp4", SAMPLE_SHOTS).path
    with progress_bar() as bar:
        result = analyze_with_progress(input, settings, bar, source)
        source = result.source
        console.print(f"{source.info.path.name}: {source.info.description}; layout {source.layout.name} ({source.layout_reason}), "
                      f"eye {source.eye_width_px}x{source.eye_height_px} px")
        plots = bar.add_task("writing report", total=len(result.shots) + 1)
        written = write_tables(result, out_dir)
        bar.advance(plots)
        written += write_plots(result, out_dir / "report", on_shot=lambda: bar.advance(plots))
        written += write_html_report(result, out_dir / "report") + write_editorial(result, out_dir / "report")
        written.append(write_summary(result, out_dir))  # last: its presence marks a finished run
    warn_about_input(result)
    listing.print(_shot_table(result))
    for shot in result.shots:
        for reason in shot.reasons:
            listing.print(f"  shot {shot.shot}: {escape(reason)}", highlight=False)
    console.print(f"Wrote {len(written)} files to {out_dir}{os.sep}")
    worst = worst_verdict(s.verdict for s in result.shots)
    if fail_on != "never" and VERDICTS.index(worst) >= VERDICTS.index(fail_on):
        raise typer.Exit(3)


def _shot_table(result) -> Table:
    table = Table(title=f"{result.display.describe()} · budget {result.limits.rule}")
    for column in ("shot", "frames", "p1 %W", "p50 %W", "p99 %W", "angle p1..p99 °", "behind", "verdict"):
        table.add_column(column, no_wrap=True)
    for s in result.shots:
        table.add_row(str(s.shot), f"{s.start_frame}–{s.end_frame}", f"{s.disp_p1_pct:+.2f}", f"{s.disp_p50_pct:+.2f}",
                      f"{s.disp_p99_pct:+.2f}", f"{s.angle_p1_deg:+.2f}..{s.angle_p99_deg:+.2f}", f"{100 * s.behind_share:.0f} %",
                      f"[{VERDICT_STYLES[s.verdict]}]{s.verdict}[/]")
    return table
