"""`comfort reposition`: a smooth per-shot ZDP shift from a recipe, re-rendered as packed stereo and anaglyph."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import cv2
import typer
from rich.table import Table

from comfortkit.commands.analyze import analyze_with_progress, ensure_writable_folder, read_cuts, warn_about_input, warn_decode_problems
from comfortkit.commands.options import (AnalysisFpsOption, CacheDirOption, CutsOption, CutThresholdOption, LayoutOption,
                                         MatcherOption, RightOption, SwapEyesOption, WeightsOption, WidthOption)
from comfortkit.console import console, listing, progress_bar
from comfortkit.errors import UserError

if TYPE_CHECKING:
    from comfortkit.io.photos import PhotoSource
    from comfortkit.render.rerender import FramePlan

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
    container: Optional[str] = typer.Option(None, "--container", help="Container of the videos: mp4 or mkv (default: mkv for a Matroska input, whose subtitles and audio mp4 may not hold; else mp4)."),
    no_subtitles: bool = typer.Option(False, "--no-subtitles", help="Leave the input's subtitle streams out (with a warning)."),
) -> None:
    """Re-position the zero-disparity plane shot by shot so that every frame fits the recipe's comfort budget.

    The shift Δ (px at the per-eye width; d_new = d_old − Δ, Δ > 0 pushes the scene behind the screen)
    is smooth within shots, speed-limited and held to a depth jump at cuts. Writes zdp.csv,
    report/zdp_shots.csv, report/zdp_depth_script.png, report/index.html, report/shots.otio, report/markers.edl,
    report/zdp_nuke.csv and, unless --dry-run, <stem>.sbs.mp4 and
    <stem>.anaglyph.mp4 (.mkv with --container mkv) with the input's audio and subtitles.
    """
    from comfortkit.cache import prepare_cache_root  # numpy, scipy, OpenCV, PyAV: loaded only when the command runs
    from comfortkit.io.layout import LAYOUTS, layout_by_name
    from comfortkit.io.photos import PhotoSource
    from comfortkit.io.video import open_stereo
    from comfortkit.io.writer import CONTAINERS, OutputSettings, check_output, default_container, dropped_subtitles
    from comfortkit.pipeline import AnalysisSettings
    from comfortkit.recipe import load_recipe
    from comfortkit.render.anaglyph import METHODS
    from comfortkit.render.eye_corrections import EyeCorrections
    from comfortkit.render.rerender import output_sizes, rerender

    chosen = load_recipe(recipe)
    encode = chosen.encode_settings(codec, crf, preset)
    method = anaglyph_method or chosen["render.anaglyph"]
    if method != "none" and method not in METHODS:
        raise UserError(f"Unknown anaglyph method '{method}'; choose none or one of: {', '.join(METHODS)}.")
    if out_layout is not None and layout_by_name(out_layout).one_view_per_frame:
        raise UserError("--out-layout must be a packing of both eyes in one frame: sbs, hsbs, tab or htab.")
    out_dir = out or Path(f"{input.stem}.reposition")
    source = open_stereo(input, layout, right, swap_eyes)  # inputs are checked before the output folder exists
    packed = layout_by_name(out_layout) if out_layout else (LAYOUTS["sbs"] if source.layout.one_view_per_frame else source.layout)
    output = OutputSettings(container or default_container(input), subtitles=not no_subtitles)
    if not dry_run and not isinstance(source, PhotoSource):
        packed_size, anaglyph_size = output_sizes(source, packed)
        check_output(input, [packed_size] if method == "none" else [packed_size, anaglyph_size], encode, output)
    settings = AnalysisSettings(display=chosen.display, budget=chosen["budget.rule"], matcher=matcher, matcher_weights=weights,
                                layout=layout, right=right, swap_eyes=swap_eyes, analysis_fps=analysis_fps,
                                matching_width_px=width, cut_frames=read_cuts(cuts, source), cut_threshold=cut_threshold, cache_root=cache_dir,
                                qc_limits=chosen.qc_limits)
    prepare_cache_root(settings.cache_root)
    ensure_writable_folder(out_dir)
    from comfortkit.corrections import enabled_corrections, plan_corrections, swapped_shots
    from comfortkit.render.plan import render_plan  # matplotlib and the renderer: once every setting has been checked
    from comfortkit.editorial import write_editorial
    from comfortkit.report.html import write_html_report
    from comfortkit.report.reposition import shot_rows, write_zdp_outputs

    with progress_bar() as bar:
        analysis = analyze_with_progress(input, settings, bar, source)
    warn_about_input(analysis)
    corrections = plan_corrections(analysis, enabled_corrections(chosen))
    plan, frame_plan, _ = render_plan(analysis, chosen, swapped_shots(corrections))
    limits = chosen.limits
    title = f"ZDP plan: {source.info.path.name} · recipe {chosen.name} · {chosen.display.describe()} · budget {limits.rule}"
    written = write_zdp_outputs(plan, limits, title, out_dir, analysis.frame_times_s, corrections)
    written += write_html_report(analysis, out_dir / "report", title, plan, limits) + write_editorial(analysis, out_dir / "report", plan)
    if not dry_run and isinstance(source, PhotoSource):
        if corrections:
            console.print("[yellow]warning:[/] the recipe's eye corrections (correct.*) are applied to videos only, not to photos")
        written += _reposition_photos(source, frame_plan, out_dir, method)
    elif not dry_run:
        stem, suffix = input.stem, f".{output.container}"
        if dropped := dropped_subtitles(input, output):
            console.print(f"[yellow]warning:[/] {dropped} subtitle stream(s) of the input are left out (--no-subtitles)")
        with progress_bar() as bar:
            task = bar.add_task("rendering", total=analysis.frame_count)
            result = rerender(source, frame_plan, out_dir / f"{stem}.sbs{suffix}", packed,
                              None if method == "none" else out_dir / f"{stem}.anaglyph{suffix}", method, encode, output,
                              on_frame=lambda done: bar.update(task, completed=done),
                              corrections=EyeCorrections(corrections, source.eye_width_px, source.eye_height_px) if corrections else None)
        written += result.outputs
        for kind in ("sbs", "anaglyph"):  # videos of an earlier run this one replaced (other container, no anaglyph)
            for stale in {out_dir / f"{stem}.{kind}.{ext}" for ext in CONTAINERS} - set(result.outputs):
                stale.unlink(missing_ok=True)
        if (result.decode_errors, result.missing_frames) != (analysis.decode_errors, analysis.missing_frames):
            warn_decode_problems(result.decode_errors, result.missing_frames)  # the second decode pass fared differently
    listing.print(_shot_table(shot_rows(plan, limits), title))
    console.print(f"Wrote {len(written)} files to {out_dir}{os.sep}")


def _reposition_photos(source: PhotoSource, plan: FramePlan, out_dir: Path, method: str) -> list[Path]:
    """Each photo shifted by its planned Δ (scaled to its own width), in its format, plus an anaglyph PNG."""
    import cv2

    from comfortkit.io.photos import PHOTO_SUFFIXES, read_photo, repositioned_name, write_photo
    from comfortkit.render.anaglyph import anaglyph
    from comfortkit.render.hit import shift_views
    from comfortkit.writing import atomic_path

    written = []
    for index, path in enumerate(source.files):
        left, right, _ = read_photo(path, source.requested_layout)
        if source.swap_eyes:
            left, right = right, left
        scale = left.shape[1] / source.eye_width_px  # plan is in px at the first photo's width
        left, right = shift_views(left, right, plan.shift_px[index] * scale, left.shape[1], left.shape[0], plan.crop_px[index] * scale,
                                  window_left_px=plan.window_left_px[index] * scale, window_right_px=plan.window_right_px[index] * scale)
        name = repositioned_name(path)
        written.append(write_photo(out_dir / name, PHOTO_SUFFIXES[path.suffix.lower()], left, right))
        if method != "none":
            target = out_dir / f"{path.stem}.anaglyph.png"
            with atomic_path(target) as temporary:
                temporary.write_bytes(cv2.imencode(".png", cv2.cvtColor(anaglyph(left, right, method), cv2.COLOR_RGB2BGR))[1].tobytes())
            written.append(target)
    return written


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
