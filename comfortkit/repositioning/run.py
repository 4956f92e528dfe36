"""Repositioning, orchestrated as ``analysis/run.py`` orchestrates analysis: analysis, ZDP trajectory, render.

``prepare_reposition`` checks every option, file and output setting and opens the input before a
frame is decoded; the returned :class:`Reposition` then analyses (``analyse``), plans and writes the
trajectory and its reports (``plan``), and re-renders the video or the photos (``render``).
:func:`reposition` runs all three, as ``comfort reposition`` does.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from comfortkit.analysis.cache import prepare_cache_root
from comfortkit.analysis.result import Analysis
from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings
from comfortkit.choices import lookup, spelled_out
from comfortkit.errors import UserError
from comfortkit.io.layout import PACKINGS, Layout, layout_by_name
from comfortkit.io.open import open_stereo
from comfortkit.io.output_settings import CONTAINERS, EncodeSettings, OutputSettings, default_container
from comfortkit.io.photos import (
    PHOTO_SUFFIXES,
    PhotoSource,
    read_photo,
    repositioned_name,
    write_photo,
)
from comfortkit.io.source import StereoSource
from comfortkit.io.writer import check_output
from comfortkit.render.anaglyph import anaglyph
from comfortkit.render.anaglyph_methods import METHODS
from comfortkit.render.eye_corrections import EyeCorrections
from comfortkit.render.hit import floating_window_px, shift_views
from comfortkit.render.rerender import FramePlan, RenderResult, default_packing, output_sizes, rerender
from comfortkit.repositioning.corrections import ShotCorrection, enabled_corrections, plan_corrections, swapped_shots
from comfortkit.repositioning.recipe import Recipe, load_recipe
from comfortkit.repositioning.zdp import Trajectory, TrajectoryInput, plan_trajectory
from comfortkit.runtime.writing import atomic_path, ensure_writable_folder
from comfortkit.subtitling.cue_table import cue_rows, write_cue_table
from comfortkit.subtitling.cues import SubtitleFile
from comfortkit.subtitling.placement import PlacedCue
from comfortkit.subtitling.run import subtitles_for, write_depth_files
from comfortkit.subtitling.shifted import shifted_cues

NO_ANAGLYPH = "none"
"""The anaglyph method that writes no anaglyph."""


def trajectory_input(
    analysis: Analysis, recipe: Recipe, swapped: frozenset[int] = frozenset()
) -> tuple[TrajectoryInput, np.ndarray]:
    """The analysed frames with statistics (frames with too few valid pixels are left out) in px at N.

    ``swapped``: shots whose eyes the render swaps back (comfortkit.repositioning.corrections): their disparity
    is negated (p1 <-> -p99). Returns the input and the mask of the analysis rows it kept.
    """
    table = analysis.frames
    n = analysis.source.eye_width_px
    keep = np.isfinite(table.disp_p1_pct) & np.isfinite(table.disp_p99_pct) & np.isfinite(table.disp_p50_pct)
    flip = np.isin(table.shot, list(swapped))

    def px(percentile: int) -> np.ndarray:
        def column(p: int) -> np.ndarray:
            return np.asarray(getattr(table, f"disp_p{p}_pct"), dtype=np.float64)

        return np.where(flip, -column(100 - percentile), column(percentile))[keep] * n / 100.0

    data = TrajectoryInput(
        frame=table.frame[keep],
        shot=table.shot[keep],
        lo_px=px(1),
        hi_px=px(99),
        median_px=px(50),
        frame_count=analysis.frame_count,
        fps=analysis.source.info.fps,
        eye_width_px=n,
        target_px=px(recipe["placement.percentile"]),
        shot_start_frames=np.array([s.start_frame for s in analysis.shots]),
    )
    return data, keep


def render_plan(
    analysis: Analysis, recipe: Recipe, swapped: frozenset[int] = frozenset()
) -> tuple[Trajectory, FramePlan, np.ndarray]:
    """The trajectory, the per-frame plan (with floating windows if the recipe asks) and the kept-rows mask;
    ``swapped``: shots whose eyes are swapped back (their disparity negated)."""
    data, keep = trajectory_input(analysis, recipe, swapped)
    trajectory = plan_trajectory(data, recipe.trajectory_settings())
    windows = np.zeros((2, analysis.frame_count))
    if recipe["render.floating_window"]:
        for side, share in enumerate((analysis.frames.window_left_share, analysis.frames.window_right_share)):
            widths = floating_window_px(trajectory.sample_shot, trajectory.hi_after_px, np.asarray(share)[keep])
            windows[side] = [widths.get(int(s), 0.0) for s in trajectory.shot]
    return trajectory, FramePlan(trajectory.shift_px, trajectory.crop_px, windows[0], windows[1]), keep


def encode_settings(
    recipe: Recipe, codec: str | None = None, crf: int | None = None, preset: str | None = None
) -> EncodeSettings:
    """The recipe's encoder settings, each overridable (command-line flags)."""
    return EncodeSettings(
        codec or recipe["render.codec"], recipe["render.crf"] if crf is None else crf, preset or recipe["render.preset"]
    )


def anaglyph_method(recipe: Recipe, override: str | None = None) -> str:
    """The anaglyph method (``override``, else the recipe's ``render.anaglyph``), checked; ``none`` writes none."""
    if override is not None:
        if override != NO_ANAGLYPH:
            lookup(METHODS, override, "anaglyph method", also=(NO_ANAGLYPH,))
        return override
    method = recipe["render.anaglyph"]
    if method not in METHODS:
        raise UserError(
            f"Recipe {recipe.source}: 'render.anaglyph' must be one of {', '.join(METHODS)}, not {method!r}."
        )
    return method


@dataclass
class PlanResult:
    """The planned trajectory, its per-frame render plan, the report title and the files written so far."""

    trajectory: Trajectory
    frame_plan: FramePlan
    title: str
    written: list[Path] = field(default_factory=list)
    corrections: list[ShotCorrection] = field(default_factory=list)
    """The right eye's per-shot corrections the recipe's ``correct.*`` keys ask for (corrections.py)."""
    cues: list[PlacedCue] = field(default_factory=list)
    """The --subtitles cues with their depth moved by the shift (subtitling/shifted.py)."""


@dataclass
class RepositionResult:
    """What :func:`reposition` did: the analysis, the plan, every file written, the render pass (None: no video)."""

    analysis: Analysis
    plan: PlanResult
    written: list[Path]
    render: RenderResult | None


@dataclass(frozen=True)
class Reposition:
    """A checked repositioning job (``prepare_reposition``): the recipe, the opened input and every output setting."""

    input: Path
    recipe: Recipe
    out_dir: Path
    source: StereoSource
    settings: AnalysisSettings
    packed_layout: Layout
    anaglyph_method: str
    encode: EncodeSettings
    output: OutputSettings
    dry_run: bool
    subtitle_file: SubtitleFile | None = None

    @property
    def writes_video(self) -> bool:
        """Whether ``render`` writes videos (not a dry run, not photos)."""
        return not self.dry_run and not isinstance(self.source, PhotoSource)

    def analyse(self, on_frame: Callable[[int, int], None] | None = None) -> Analysis:
        """``analysis.run.analyze`` of the opened input with the recipe's display, budget and QC limits."""
        return analyze(self.input, self.settings, on_frame=on_frame, source=self.source)

    def plan(self, analysis: Analysis) -> PlanResult:
        """Plan the trajectory and write zdp.csv and the report (report/zdp_*, index.html, shots.otio, markers.edl)."""
        from comfortkit.report.editor_files import write_editorial  # the report writers (matplotlib): only once planned
        from comfortkit.report.html import write_html_report
        from comfortkit.report.zdp_files import write_zdp_outputs

        corrections = plan_corrections(analysis, enabled_corrections(self.recipe))
        trajectory, frame_plan, _ = render_plan(analysis, self.recipe, swapped_shots(corrections))
        limits = self.recipe.limits
        title = (
            f"ZDP plan: {self.source.info.path.name} · recipe {self.recipe.name} · {self.recipe.display.describe()} "
            f"· budget {limits.rule}"
        )
        written = write_zdp_outputs(trajectory, limits, title, self.out_dir, analysis.frame_times_s, corrections)
        cues: list[PlacedCue] = []
        rows = None
        if self.subtitle_file is not None:
            cues = shifted_cues(
                self.subtitle_file,
                trajectory.shift_px,
                trajectory.crop_px,
                self.source.eye_width_px,
                analysis.source.info.fps,
            )
            rows = cue_rows(cues, self.source.eye_width_px, self.source.eye_height_px, analysis.clock)
            written += write_depth_files(
                cues, analysis.source.info.fps, analysis.frame_count, self.out_dir, self.input.stem
            )
            written.append(write_cue_table(rows, self.out_dir / "cues.csv"))
        written += write_html_report(analysis, self.out_dir / "report", title, trajectory, limits, cues=rows)
        written += write_editorial(analysis, self.out_dir / "report", trajectory, cues=rows)
        return PlanResult(trajectory, frame_plan, title, written, corrections, cues)

    def render(
        self, plan: PlanResult, on_frame: Callable[[int], None] | None = None
    ) -> tuple[list[Path], RenderResult | None]:
        """Write the shifted photos, or the packed and anaglyph videos (removing the stale ones of an earlier run)."""
        if self.dry_run:
            return [], None
        if not self.writes_video:
            assert isinstance(self.source, PhotoSource)  # not a dry run: photos
            return reposition_photos(self.source, plan.frame_plan, self.out_dir, self.anaglyph_method), None
        stem, suffix = self.input.stem, f".{self.output.container}"
        anaglyph_path = None if self.anaglyph_method == NO_ANAGLYPH else self.out_dir / f"{stem}.anaglyph{suffix}"
        result = rerender(
            self.source,
            plan.frame_plan,
            self.out_dir / f"{stem}.sbs{suffix}",
            self.packed_layout,
            anaglyph_path,
            self.anaglyph_method,
            self.encode,
            self.output,
            on_frame=on_frame,
            corrections=(
                EyeCorrections(plan.corrections, self.source.eye_width_px, self.source.eye_height_px)
                if plan.corrections
                else None
            ),
        )
        for kind in ("sbs", "anaglyph"):  # videos of an earlier run this one replaced (other container, no anaglyph)
            for stale in {self.out_dir / f"{stem}.{kind}.{ext}" for ext in CONTAINERS} - set(result.outputs):
                stale.unlink(missing_ok=True)
        return list(result.outputs), result


def prepare_reposition(
    input: str | Path,
    recipe: str | Path | Recipe = "tv-sky",
    out: str | Path | None = None,
    *,
    dry_run: bool = False,
    out_layout: str | None = None,
    codec: str | None = None,
    crf: int | None = None,
    preset: str | None = None,
    anaglyph: str | None = None,
    container: str | None = None,
    subtitles: bool = True,
    cuts: Callable[[StereoSource], tuple[int, ...] | None] | None = None,
    subtitle_file: str | Path | None = None,
    **settings: Any,
) -> Reposition:
    """Check everything and open the input; create the output folder (default ``./<stem>.reposition``) last.

    ``settings`` are :class:`AnalysisSettings` fields (``layout``, ``right``, ``swap_eyes``, ``matcher`` …;
    display, budget and QC limits come from the recipe); ``cuts`` gives the cut frames of the opened input;
    ``subtitle_file``: subtitles whose depth moves with the shift (written as ``comfort subtitles`` writes them).
    """
    input = Path(input)
    chosen = recipe if isinstance(recipe, Recipe) else load_recipe(recipe)
    encode = encode_settings(chosen, codec, crf, preset)
    method = anaglyph_method(chosen, anaglyph)
    if out_layout is not None and layout_by_name(out_layout).one_view_per_frame:
        raise UserError(f"--out-layout must be a packing of both eyes in one frame: {spelled_out(PACKINGS)}.")
    out_dir = Path(out) if out is not None else Path(f"{input.stem}.reposition")
    layout, right, swap_eyes = settings.get("layout", "auto"), settings.get("right"), settings.get("swap_eyes", False)
    source = open_stereo(input, layout, right, swap_eyes)  # inputs are checked before the output folder exists
    packed = layout_by_name(out_layout) if out_layout else default_packing(source)
    photos = isinstance(source, PhotoSource)  # photos are written in their own formats, not in a container
    output = OutputSettings(container or ("mp4" if photos else default_container(input)), subtitles=subtitles)
    if not dry_run and not photos:
        packed_size, anaglyph_size = output_sizes(source, packed)
        check_output(
            input,
            [packed_size] if method == NO_ANAGLYPH else [packed_size, anaglyph_size],
            encode,
            output,
            packing=packed,
            same_packing=packed == source.layout,
        )
    cues = None if subtitle_file is None else subtitles_for(source, subtitle_file)
    analysis_settings = AnalysisSettings(
        display=chosen.display,
        budget=chosen["budget.rule"],
        qc_limits=chosen.qc_limits,
        **{**settings, "cut_frames": cuts(source) if cuts else settings.get("cut_frames")},
    )
    prepare_cache_root(analysis_settings.cache_root)
    ensure_writable_folder(out_dir)
    return Reposition(input, chosen, out_dir, source, analysis_settings, packed, method, encode, output, dry_run, cues)


def reposition(
    input: str | Path, recipe: str | Path | Recipe = "tv-sky", out: str | Path | None = None, **options: Any
) -> RepositionResult:
    """Analyse ``input``, plan its ZDP trajectory with ``recipe``, write what ``comfort reposition`` writes to ``out``.

    ``options``: those of :func:`prepare_reposition` (``dry_run``, ``out_layout``, ``anaglyph``, ``matcher`` …).
    """
    job = prepare_reposition(input, recipe, out, **options)
    analysis = job.analyse()
    plan = job.plan(analysis)
    rendered, render = job.render(plan)
    return RepositionResult(analysis, plan, plan.written + rendered, render)


def reposition_photos(source: PhotoSource, plan: FramePlan, out_dir: Path, method: str) -> list[Path]:
    """Each photo shifted by its planned Δ (scaled to its own width), in its format, plus an anaglyph PNG."""
    written = []
    for index, path in enumerate(source.files):
        left, right, _ = read_photo(path, source.requested_layout)
        left, right = source.eyes(left, right)
        scale = left.shape[1] / source.eye_width_px  # plan is in px at the first photo's width
        left, right = shift_views(
            left,
            right,
            plan.shift_px[index] * scale,
            left.shape[1],
            left.shape[0],
            plan.crop_px[index] * scale,
            window_left_px=plan.window_left_px[index] * scale,
            window_right_px=plan.window_right_px[index] * scale,
        )
        written.append(write_photo(out_dir / repositioned_name(path), PHOTO_SUFFIXES[path.suffix.lower()], left, right))
        if method != NO_ANAGLYPH:
            target = out_dir / f"{path.stem}.anaglyph.png"
            with atomic_path(target) as temporary:
                temporary.write_bytes(
                    cv2.imencode(".png", cv2.cvtColor(anaglyph(left, right, method), cv2.COLOR_RGB2BGR))[1].tobytes()
                )
            written.append(target)
    return written
