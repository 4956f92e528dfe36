"""`comfort bench`: the signed-disparity benchmark (ZDPShift protocol) over registered matchers."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from comfortkit.commands.options import parse_numbers
from comfortkit.console import console, listing, print_error, progress_bar
from comfortkit.constants import PAPER_DELTAS_PX, REFERENCE_WIDTH_PX
from comfortkit.errors import UserError

SHARED_PAIRS_FOLDER = Path("../shared/data/pairs")


def bench(
    pair: Annotated[
        list[str] | None,
        typer.Option(
            metavar="LEFT,RIGHT,GT",
            help="A pair with ground truth: three paths separated by commas (GT: PFM, or "
            "PNG/PGM with --gt-scale). Repeatable.",
        ),
    ] = None,
    gt_scale: Annotated[
        list[float] | None,
        typer.Option(
            metavar="S",
            help="Per --pair, in order: disparity px = stored value / S (Middlebury 2003 quarter 4, Tsukuba 16, "
            "KITTI 256; 1 for PFM).",
        ),
    ] = None,
    mask: Annotated[
        list[Path] | None,
        typer.Option(
            metavar="MASK",
            help="Per --pair, in order: non-occlusion mask (8-bit, 255 = scored). Without it occlusions are derived "
            "from the ground truth.",
        ),
    ] = None,
    builtin: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME",
            help=(
                "Built-in pair: motorcycle, tsukuba, venus or teddy. Repeatable. "
                "Default motorcycle when no pair is given."
            ),
        ),
    ] = None,
    shared_pairs: Annotated[
        bool,
        typer.Option(
            help="Add tsukuba, venus and teddy from ../shared/data/pairs (or the copies shipped in the package)."
        ),
    ] = False,
    pairs: Annotated[
        Path | None,
        typer.Option(
            metavar="FOLDER|CSV",
            help="A folder in the shared layout (tsukuba/, venus/, teddy/) or a CSV manifest "
            "(name,left,right,disparity,scale,mask; paths relative to it).",
        ),
    ] = None,
    matcher: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME",
            help="Matcher to compare. Repeatable; default every registered matcher that needs no option.",
        ),
    ] = None,
    option: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME.KEY=VALUE", help="A matcher option, e.g. raft.weights=raftstereo-middlebury.pth. Repeatable."
        ),
    ] = None,
    width_px: Annotated[
        int,
        typer.Option(
            "--width-px",
            "--width",
            min=64,
            max=7680,
            help="Inference width; pairs are scaled to it, errors are px at it.",
        ),
    ] = REFERENCE_WIDTH_PX,
    deltas_px: Annotated[
        str,
        typer.Option(
            metavar="LIST|wide",
            help="ZDP shifts Δ in px at 960 px width (scaled with --width-px), comma-separated, or 'wide' for ±96 px.",
        ),
    ] = ",".join(f"{delta:g}" for delta in PAPER_DELTAS_PX),
    clip_frames: Annotated[
        int,
        typer.Option(
            min=0,
            help="Also measure temporal EPE on clips of this many frames rendered from each pair (Δ drifting "
            "-16 to +32 px at 960 px); 0 skips it.",
        ),
    ] = 0,
    repeats: Annotated[int, typer.Option(min=1, help="Calls per measurement; the time reported is the fastest.")] = 1,
    json_path: Annotated[
        Path | None, typer.Option("--json", metavar="FILE", help="Write every result as JSON here.")
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(metavar="DIR", help="Write bench.md (table) and bench.png (EPE vs Δ) into this folder."),
    ] = None,
) -> None:
    """Measure signed matchers at several zero-disparity-plane shifts Δ: EPE, bad-1/bad-3, behind share, time."""
    from comfortkit.bench import (  # numpy, OpenCV:
        WIDE_DELTAS_PX,
        buildable_matchers,
        check_deltas,
        deltas_at_width,
        markdown,
        plot_epe,  # loaded only when the command runs
        run_bench,
        write_json,
    )
    from comfortkit.matchers import check
    from comfortkit.writing import ensure_writable_folder, write_text_atomic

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


def _summary(report) -> Table:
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


def _options(items: list[str]) -> dict[str, dict]:
    """``NAME.KEY=VALUE`` strings as {name: {key: value}}; numbers become int or float."""
    options: dict[str, dict] = {}
    for item in items:
        target, _, value = item.partition("=")
        name, _, key = target.partition(".")
        if not (name and key and value):
            raise UserError(f"--option takes NAME.KEY=VALUE (e.g. raft.weights=model.pth), not '{item}'.")
        for kind in (int, float):
            try:
                value = kind(value)
                break
            except ValueError:
                pass
        options.setdefault(name, {})[key] = value
    return options


def _pairs(triples, scales, masks, builtins, shared, folder_or_manifest):
    from comfortkit.bench import builtin_pair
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
        chosen.append(load_pair(*paths, scale=scales[i] if scales else None, mask=masks[i] if masks else None))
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
