"""`comfort bench`: the signed-disparity benchmark (ZDPShift protocol) over registered matchers."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.table import Table

from comfortkit.cli.options import OUTPUTS, parse_numbers
from comfortkit.constants import PAPER_DELTAS_PX, REFERENCE_WIDTH_PX
from comfortkit.errors import UserError
from comfortkit.runtime.console import console, listing, print_error, progress_bar

if TYPE_CHECKING:
    from comfortkit.groundtruth.zdpshift import BenchReport
    from comfortkit.io.pairs import StereoPair

SHARED_PAIRS_FOLDER = Path("../shared/data/pairs")

PAPER_DELTAS = ",".join(f"{delta:g}" for delta in PAPER_DELTAS_PX)
"""--deltas when not given: the seed paper's ZDP shifts (px at 960 px)."""


PAIRS = "Pairs"
BUILTIN_PAIRS = "Built-in pairs"
MATCHERS = "Matchers"
MEASUREMENT = "Measurement"


def bench(
    pair: Annotated[
        list[str] | None,
        typer.Option(
            metavar="LEFT,RIGHT,GT",
            help="Left, right and ground-truth paths (GT: PFM, or PNG/PGM with --gt-scale). Repeatable.",
            rich_help_panel=PAIRS,
        ),
    ] = None,
    gt_scale: Annotated[
        list[float] | None,
        typer.Option(
            metavar="S",
            help="Per --pair: GT px = stored value / S (Middlebury 2003 quarter 4, Tsukuba 16, KITTI 256).",
            rich_help_panel=PAIRS,
        ),
    ] = None,
    mask: Annotated[
        list[Path] | None,
        typer.Option(
            metavar="MASK",
            help="Per --pair: 8-bit non-occlusion mask, 255 = scored (default: occlusions from the GT).",
            rich_help_panel=PAIRS,
        ),
    ] = None,
    pairs: Annotated[
        Path | None,
        typer.Option(
            metavar="FOLDER|CSV",
            help="A folder in the shared layout (tsukuba/, venus/, teddy/) or a CSV manifest "
            "(name,left,right,disparity,scale,mask).",
            rich_help_panel=PAIRS,
        ),
    ] = None,
    builtin: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME",
            help="motorcycle, tsukuba, venus or teddy. Repeatable; motorcycle when no pair is given.",
            rich_help_panel=BUILTIN_PAIRS,
        ),
    ] = None,
    shared_pairs: Annotated[
        bool,
        typer.Option(
            help="Add tsukuba, venus and teddy from ../shared/data/pairs (else the shipped copies).",
            rich_help_panel=BUILTIN_PAIRS,
        ),
    ] = False,
    matcher: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME",
            help="Matcher to compare. Repeatable; default: every registered one that needs no option.",
            rich_help_panel=MATCHERS,
        ),
    ] = None,
    option: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME.KEY=VALUE",
            help="A matcher option, e.g. raft.weights=raftstereo-middlebury.pth. Repeatable.",
            rich_help_panel=MATCHERS,
        ),
    ] = None,
    width_px: Annotated[
        int,
        typer.Option(
            "--width-px",
            "--width",
            metavar="PX",
            min=64,
            max=7680,
            help="Inference width: pairs are scaled to it, errors are px at it.",
            rich_help_panel=MEASUREMENT,
        ),
    ] = REFERENCE_WIDTH_PX,
    deltas_px: Annotated[
        str,
        typer.Option(
            metavar="LIST|wide",
            help="ZDP shifts Δ, px at 960 px (scaled with --width-px), comma-separated; wide: ±96 px.",
            rich_help_panel=MEASUREMENT,
        ),
    ] = PAPER_DELTAS,
    clip_frames: Annotated[
        int,
        typer.Option(
            min=0,
            help="Temporal EPE on clips of this many frames, Δ drifting -16 to +32 px; 0: none.",
            rich_help_panel=MEASUREMENT,
        ),
    ] = 0,
    repeats: Annotated[
        int,
        typer.Option(min=1, help="Calls per measurement; the fastest is reported.", rich_help_panel=MEASUREMENT),
    ] = 1,
    json_path: Annotated[
        Path | None,
        typer.Option("--json", metavar="FILE", help="Write every result as JSON here.", rich_help_panel=OUTPUTS),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            metavar="DIR",
            help="Write bench.md (table) and bench.png (EPE vs Δ) into this folder.",
            rich_help_panel=OUTPUTS,
        ),
    ] = None,
) -> None:
    """Measure signed matchers at several zero-disparity-plane shifts Δ: EPE, bad-1/bad-3, behind share, time."""
    from comfortkit.groundtruth.zdpshift import (
        WIDE_DELTAS_PX,
        buildable_matchers,
        check_deltas,
        deltas_at_width,
        markdown,
        plot_epe,
        run_bench,
        write_json,
    )
    from comfortkit.matchers import check
    from comfortkit.runtime.writing import ensure_writable_folder, write_text_atomic

    try:
        deltas = (
            list(WIDE_DELTAS_PX)
            if deltas_px.strip() == "wide"
            else parse_numbers(deltas_px, "--deltas-px", "-16,0,16,24,32 or 'wide'")
        )
        check_deltas(deltas)
        options = _options(option or [])
        if json_path is not None:
            if json_path.is_dir():
                raise UserError(f"--json '{json_path}' is a folder; give a file name, e.g. {json_path / 'bench.json'}.")
            ensure_writable_folder(json_path.parent, "--json")
        if out is not None:
            ensure_writable_folder(out, "--out")
        chosen_pairs = _pairs(pair or [], gt_scale or [], mask or [], builtin or [], shared_pairs, pairs)
        if matcher:
            matchers = [check(name) for name in matcher]
        else:
            matchers, skipped = buildable_matchers(options)
            for name, reason in skipped.items():
                console.print(f"skipping {name}: {reason}", highlight=False)
        total = len(chosen_pairs) * (len(deltas_at_width(deltas, width_px)) + (clip_frames > 1)) * len(matchers)
        with progress_bar() as bar:
            task = bar.add_task("benchmarking", total=total)
            report = run_bench(
                chosen_pairs,
                matchers,
                width_px,
                deltas,
                repeats,
                options,
                clip_frames,
                progress=lambda text: bar.update(task, advance=1, description=text),
            )
    except UserError as error:
        print_error(str(error))
        raise typer.Exit(2) from None
    listing.print(_summary(report))  # the result on stdout, progress and messages on stderr
    if json_path:
        write_json(report, json_path)
    if out:
        write_text_atomic(out / "bench.md", markdown(report))
        plot_epe(report, out / "bench.png")


def _summary(report: BenchReport) -> Table:
    """EPE per Δ, bad-3 and time per matcher and pair, for the terminal (the full table goes to --out)."""
    table = Table(
        title=f"EPE (px) at {report.width_px} px per ZDP shift Δ (px); default matcher: {report.default_matcher}"
    )
    for column in ["matcher", "pair"] + [f"{d:+d}" for d in report.deltas_px] + ["bad-3 %", "s/pair", "CPU s/pair"]:
        table.add_column(column, justify="left" if column in ("matcher", "pair") else "right")
    for matcher in report.matchers():
        for pair in report.pairs():
            rows = [report.find(matcher, pair, d) for d in report.deltas_px]
            table.add_row(
                matcher,
                pair,
                *[f"{r.epe_px:.2f}" for r in rows],
                f"{sum(r.bad3_pct for r in rows) / len(rows):.1f}",
                f"{sorted(r.seconds for r in rows)[len(rows) // 2]:.3f}",
                f"{sorted(r.cpu_seconds for r in rows)[len(rows) // 2]:.3f}",
            )
    return table


def _options(items: list[str]) -> dict[str, dict[str, str | int | float]]:
    """``NAME.KEY=VALUE`` strings as {name: {key: value}}; numbers become int or float."""
    options: dict[str, dict[str, str | int | float]] = {}
    for item in items:
        target, _, text = item.partition("=")
        name, _, key = target.partition(".")
        if not (name and key and text):
            raise UserError(f"--option takes NAME.KEY=VALUE (e.g. raft.weights=model.pth), not '{item}'.")
        options.setdefault(name, {})[key] = _number_or_text(text)
    return options


def _number_or_text(text: str) -> str | int | float:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _pairs(
    triples: list[str],
    scales: list[float],
    masks: list[Path],
    builtins: list[str],
    shared: bool,
    folder_or_manifest: Path | None,
) -> list[StereoPair]:
    from comfortkit.groundtruth.zdpshift import builtin_pair
    from comfortkit.io.pairs import load_manifest, load_pair, load_shared_pairs

    if scales and len(scales) != len(triples):
        raise UserError(
            f"Give one --gt-scale per --pair ({len(triples)} pairs, {len(scales)} scales), or none for PFM."
        )
    if masks and len(masks) != len(triples):
        raise UserError(f"Give one --mask per --pair ({len(triples)} pairs, {len(masks)} masks), or none.")
    chosen = []
    for i, triple in enumerate(triples):
        paths = [p.strip() for p in triple.split(",")]
        if len(paths) != 3:
            raise UserError(f"--pair takes LEFT,RIGHT,GT (three paths separated by commas), not '{triple}'.")
        left, right, truth = paths
        chosen.append(
            load_pair(left, right, truth, scale=scales[i] if scales else None, mask=masks[i] if masks else None)
        )
    chosen += [builtin_pair(name) for name in builtins]
    if shared:
        chosen += (
            load_shared_pairs(SHARED_PAIRS_FOLDER)
            if SHARED_PAIRS_FOLDER.is_dir()
            else [builtin_pair(name) for name in ("tsukuba", "venus", "teddy")]
        )
    if folder_or_manifest:
        chosen += (
            load_shared_pairs(folder_or_manifest) if folder_or_manifest.is_dir() else load_manifest(folder_or_manifest)
        )
    chosen = chosen or [builtin_pair("motorcycle")]
    seen: dict[str, int] = {}
    for i, stereo_pair in enumerate(chosen):  # names key the report: make them unique
        seen[stereo_pair.name] = seen.get(stereo_pair.name, 0) + 1
        if seen[stereo_pair.name] > 1:
            chosen[i] = replace(stereo_pair, name=f"{stereo_pair.name}-{seen[stereo_pair.name]}")
    return chosen
