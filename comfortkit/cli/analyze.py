"""`comfort analyze`: signed disparity, per-shot comfort scores and reports for a stereo video."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.markup import escape
from rich.table import Table

from comfortkit import constants
from comfortkit.cli.common import analyze_with_progress, read_cuts, warn_about_input
from comfortkit.cli.options import (
    DISPLAY_AND_BUDGET,
    INPUT,
    OUTPUTS,
    PERFORMANCE,
    QC,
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
from comfortkit.errors import UserError
from comfortkit.qc.limits import QCLimits
from comfortkit.report import SHEETS
from comfortkit.runtime.console import console, listing, progress_bar
from comfortkit.runtime.writing import ensure_writable_folder

if TYPE_CHECKING:
    from collections.abc import Callable

    from comfortkit.analysis.catalogue import Title
    from comfortkit.analysis.frame_pass import DecodePass
    from comfortkit.analysis.result import Analysis
    from comfortkit.analysis.settings import AnalysisSettings
    from comfortkit.display import Display
    from comfortkit.io.source import StereoSource


VERDICT_STYLES = {"ok": "green", "warn": "yellow", "fail": "bold red"}
SHEET_POOL_LIKELY_S = 60.0
"""Films at least this long (s) may well flag enough shots for a pool of sheet workers (report/plots.py): its
forkserver is started, importing their modules, while the film is analysed; shorter ones draw in-process."""


QcLimitOption = typer.Option(
    [],
    "--qc-limit",
    metavar="NAME=VALUE",
    help=f"Override a QC limit (repeatable): {', '.join(QCLimits.names())}.",
    show_default=False,
    rich_help_panel=QC,
)
"""Declared once, outside the signature: its help lists the QC limits' names."""


def analyze(
    inputs: list[Path] | None = typer.Argument(
        None,
        help="Stereo video (the left eye's with --right); or a catalogue: several videos, a folder of videos or "
        "a manifest .csv.",
        show_default=False,
    ),
    sample: bool = typer.Option(
        False,
        "--sample",
        help="Analyse a built-in half-SBS clip rendered from the shipped Middlebury pairs.",
        rich_help_panel=INPUT,
    ),
    right: Path | None = RightOption,
    layout: str = LayoutOption,
    swap_eyes: bool = SwapEyesOption,
    display: str = DisplayOption,
    screen_width_m: float | None = ScreenWidthOption,
    viewing_distance_m: float | None = ViewingDistanceOption,
    eye_separation_m: float | None = EyeSeparationOption,
    budget: str = BudgetOption,
    max_jump_pct: float = typer.Option(
        constants.MAX_JUMP_PCT,
        "--max-jump-pct",
        help="Median-disparity change at a cut (%W) above which a shot is flagged.",
        rich_help_panel=DISPLAY_AND_BUDGET,
    ),
    matcher: str = MatcherOption,
    weights: Path | None = WeightsOption,
    analysis_fps: float = AnalysisFpsOption,
    sampling: str = SamplingOption,
    width: int = WidthOption,
    cuts: Path | None = CutsOption,
    cut_threshold: float = CutThresholdOption,
    no_qc: bool = typer.Option(
        False,
        "--no-qc",
        help="Skip the between-the-eyes QC (vertical, roll, scale, colour, eye order, not-3D, eye delay).",
        rich_help_panel=QC,
    ),
    qc_limit: list[str] = QcLimitOption,
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        metavar="DIR",
        help="Output folder (default: ./<input stem>.comfort).",
        rich_help_panel=OUTPUTS,
    ),
    sheets: str = typer.Option(
        "flagged",
        "--sheets",
        metavar="WHICH",
        help="Shot sheets (report/shot_NNN.png) of flagged (warn/fail) shots, all or none.",
        rich_help_panel=OUTPUTS,
    ),
    fail_on: str = typer.Option(
        "never",
        "--fail-on",
        metavar="VERDICT",
        help="Exit with status 3 if any shot is at least this bad: warn, fail or never.",
        rich_help_panel=OUTPUTS,
    ),
    workers: int | None = typer.Option(
        None,
        "--workers",
        help="Processes analysing keyframe-aligned segments, same outputs (default: one per 2 usable cores).",
        show_default=False,
        rich_help_panel=PERFORMANCE,
    ),
    scheduler: str | None = typer.Option(
        None,
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler tcp://host:port; workers read the input at its path (comfortkit\\[cluster]).",
        show_default=False,
        rich_help_panel=PERFORMANCE,
    ),
    cache_dir: Path | None = CacheDirOption,
) -> None:
    """Measure how far each shot comes in front of and goes behind the screen, and score it against a budget.

    Disparity is signed, d = x_L - x_R (+ in front), in %W of the per-eye width; angles in degrees
    for the chosen display. Writes frames.csv, shots.csv, summary.json, report/*.png (depth script, contact
    sheet, shot sheets), report/index.html and report/shots.otio + report/markers.edl (for the editor) to --out.
    A catalogue (several inputs, a folder of videos or a manifest .csv) gets one such folder per title under
    --out, catalogue.csv and catalogue.html.
    """
    from comfortkit.analysis.cache import prepare_cache_root  # numpy, OpenCV, PyAV: loaded only when the command runs
    from comfortkit.analysis.catalogue import read_titles
    from comfortkit.analysis.settings import AnalysisSettings
    from comfortkit.comfort.scoring import worst_verdict
    from comfortkit.display import display_from_options
    from comfortkit.io.open import open_stereo

    if fail_on not in ("never", "warn", "fail"):
        raise UserError(f"--fail-on must be warn, fail or never, not '{fail_on}'.")
    if sheets not in SHEETS:
        raise UserError(f"--sheets must be {', '.join(SHEETS)}, not '{sheets}'.")
    if sample == bool(inputs):
        raise UserError("Give an input video (or a catalogue), or --sample for the built-in clip.")
    titles = read_titles(inputs or [])
    if titles is not None and (right is not None or cuts is not None):
        raise UserError(
            "In a catalogue --right and --cuts are per title: give them as a manifest's right and cuts columns."
        )
    qc_limits = QCLimits().overridden(qc_limit)
    decode_pass = _segmented_decode(workers, scheduler)
    target = display_from_options(display, screen_width_m, viewing_distance_m, eye_separation_m)
    settings = AnalysisSettings(
        display=target,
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
        max_jump_pct=max_jump_pct,
        cache_root=cache_dir,
        qc=not no_qc,
        qc_limits=qc_limits,
    )
    if titles is not None:
        worst = _analyze_catalogue(
            titles,
            settings,
            out or Path("catalogue.comfort"),
            sheets,
            decode_pass,
            lambda name: display_from_options(name, screen_width_m, viewing_distance_m, eye_separation_m),
        )
        _exit_for(worst, fail_on)
        return
    given = inputs[0] if inputs else None  # None: the sample
    out_dir = out or Path(f"{given.stem if given else 'sample'}.comfort")
    source = open_stereo(given, layout, right, swap_eyes) if given else None  # before the output folder exists
    settings = replace(settings, cut_frames=read_cuts(cuts, source))
    prepare_cache_root(settings.cache_root)  # once the cut list is read: a missing one leaves nothing behind
    ensure_writable_folder(out_dir)
    from comfortkit.groundtruth.synth import SAMPLE_SHOTS, generate_clip

    if given is None:
        console.print("Rendering the sample clip (tsukuba, venus, teddy; exact ground truth)…")
        given = generate_clip(out_dir / "sample_hsbs.mp4", SAMPLE_SHOTS).path
    result = _analyze_title(given, settings, source, out_dir, sheets, decode_pass)
    _exit_for(worst_verdict(s.verdict for s in result.shots), fail_on)


def _exit_for(worst: str, fail_on: str) -> None:
    """Exit status 3 when the worst verdict is at least --fail-on."""
    from comfortkit.comfort.scoring import VERDICTS

    if fail_on != "never" and VERDICTS.index(worst) >= VERDICTS.index(fail_on):
        raise typer.Exit(3)


def _analyze_title(
    input: Path,
    settings: AnalysisSettings,
    source: StereoSource | None,
    out_dir: Path,
    sheets: str,
    decode_pass: DecodePass | None,
) -> Analysis:
    """Analyse one title and write its outputs to ``out_dir`` (summary.json last; shot sheets per ``sheets``),
    listing its shots."""
    from comfortkit.report.outputs import output_steps, write_outputs
    from comfortkit.report.plots import POOL_PRELOAD
    from comfortkit.runtime.pools import warm_forkserver

    if sheets != "none" and source is not None and source.info.duration_s >= SHEET_POOL_LIKELY_S:
        warm_forkserver(POOL_PRELOAD)  # the pool's imports (matplotlib), while the film is analysed
    with progress_bar() as bar:
        result = analyze_with_progress(input, settings, bar, source, decode_pass)
        source = result.source
        console.print(
            f"{source.info.path.name}: {source.info.description}; "
            f"layout {source.layout.name} ({source.layout_reason}), "
            f"eye {source.eye_width_px}x{source.eye_height_px} px"
        )
        task = bar.add_task("writing report", total=output_steps(result, sheets))
        written = write_outputs(result, out_dir, sheets, on_step=lambda: bar.advance(task))
    warn_about_input(result)
    listing.print(_shot_table(result))
    for shot in result.shots:
        for reason in shot.reasons:
            listing.print(f"  shot {shot.shot}: {escape(reason)}", highlight=False)
    noted = sum(bool(shot.notes) for shot in result.shots)
    if noted:
        console.print(
            f"{noted} of the {len(result.shots)} shots have notes (measures not made, or too unsure to judge; "
            "no verdict rests on them): shots.csv notes, report/index.html"
        )
    held = int(result.frames.held().sum())
    if held:
        console.print(
            f"{held} of the {len(result.frames)} analysed frames lie in still stretches and hold the measures of "
            "the frame matched before them (frames.csv: measured_frame; --sampling fixed matches them all)"
        )
    console.print(f"Wrote {len(written)} files to {out_dir}{os.sep}")
    return result


def _analyze_catalogue(
    titles: list[Title],
    settings: AnalysisSettings,
    out_root: Path,
    sheets: str,
    decode_pass: DecodePass | None,
    display_named: Callable[[str], Display],
) -> str:
    """Every unfinished title into its own folder under ``out_root``, then catalogue.csv; the worst verdict.

    All titles are opened and their settings checked before the first frame of any is decoded.
    """
    from comfortkit.analysis.cache import prepare_cache_root
    from comfortkit.analysis.catalogue import catalogue_row, finished_summary, made_as_wanted, write_catalogue
    from comfortkit.comfort.scoring import worst_verdict
    from comfortkit.io.open import open_stereo
    from comfortkit.report.catalogue_html import write_catalogue_html

    planned: list[tuple[Title, AnalysisSettings | None, StereoSource | None]] = []
    for title in titles:
        own = replace(
            settings,
            display=display_named(title.display) if title.display else settings.display,
            budget=title.budget or settings.budget,
            layout=title.layout or settings.layout,
            right=title.right,
        )
        finished = finished_summary(out_root / title.name)
        if finished is not None and made_as_wanted(finished, out_root / title.name, own.record(), title.cuts):
            planned.append((title, None, None))
            continue
        if finished is not None:
            console.print(
                f"{title.name}: analysed by an earlier run with other settings or an older cut list: analysing again"
            )
        if not title.path.exists():
            raise UserError(f"Input '{title.path}' does not exist.")
        opened = open_stereo(title.path, own.layout, own.right, own.swap_eyes)
        planned.append((title, replace(own, cut_frames=read_cuts(title.cuts, opened)), opened))
    prepare_cache_root(settings.cache_root)
    ensure_writable_folder(out_root)
    for title, wanted, source in planned:
        folder = out_root / title.name
        if wanted is None:
            console.print(escape(f"{title.name}: finished by an earlier run ({folder / 'summary.json'}), skipped"))
            continue
        ensure_writable_folder(folder)
        _analyze_title(title.path, wanted, source, folder, sheets, decode_pass)
    rows = [catalogue_row(title, _finished(out_root / title.name)) for title, _, _ in planned]
    table, page = write_catalogue(rows, out_root), write_catalogue_html(rows, out_root)
    console.print(f"Wrote {escape(str(table))} and {escape(str(page))} ({len(rows)} titles)")
    return worst_verdict(row["verdict"] for row in rows)


def _finished(folder: Path) -> dict:
    """The summary of a title every run so far has finished (skipped as finished, or just analysed)."""
    from comfortkit.analysis.catalogue import finished_summary

    summary = finished_summary(folder)
    assert summary is not None, f"{folder}: analysed or skipped as finished, yet without summary.json"
    return summary


def _segmented_decode(workers: int | None, scheduler: str | None) -> DecodePass | None:
    """The segmented decode pass for --workers (None: segment_plan.default_workers()) or --scheduler, None for the
    single pass; a scheduler is reached now, before any decoding."""
    from comfortkit.analysis.segment_plan import default_workers
    from comfortkit.analysis.segments import SegmentedDecode

    if workers is None:
        workers = default_workers() if scheduler is None else 1
    if workers == 1 and scheduler is None:
        return None

    decode_pass = SegmentedDecode(workers=workers, scheduler=scheduler)
    if scheduler is not None:
        from comfortkit.analysis.cluster import connect

        connect(scheduler).close()
    return decode_pass


def _shot_table(result: Analysis) -> Table:
    table = Table(title=f"{result.display.describe()} · budget {result.limits.rule}")
    for column in ("shot", "frames", "p1 %W", "p50 %W", "p99 %W", "angle p1..p99 °", "behind", "verdict"):
        table.add_column(column, no_wrap=True)
    for s in result.shots:
        table.add_row(
            str(s.shot),
            f"{s.start_frame}–{s.end_frame}",
            f"{s.disp_p1_pct:+.2f}",
            f"{s.disp_p50_pct:+.2f}",
            f"{s.disp_p99_pct:+.2f}",
            f"{s.angle_p1_deg:+.2f}..{s.angle_p99_deg:+.2f}",
            f"{100 * s.behind_share:.0f} %",
            f"[{VERDICT_STYLES[s.verdict]}]{s.verdict}[/]",
        )
    return table
