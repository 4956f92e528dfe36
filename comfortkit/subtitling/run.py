"""``comfort subtitles``, orchestrated: open and check everything, analyse the film (shared cache), measure the
picture under every cue, place (or check) each cue's depth, write the depth files and the report, burn in on request.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from comfortkit.analysis.cache import prepare_cache_root
from comfortkit.analysis.result import Analysis
from comfortkit.analysis.run import analyze
from comfortkit.analysis.settings import AnalysisSettings, create_matcher
from comfortkit.errors import UserError
from comfortkit.io.open import open_stereo
from comfortkit.io.output_settings import EncodeSettings, OutputSettings, default_container
from comfortkit.io.photos import PhotoSource
from comfortkit.io.source import StereoSource
from comfortkit.io.writer import check_output
from comfortkit.render.rerender import FramePlan, default_packing, rerender
from comfortkit.render.subtitle_burn import BurnCue, SubtitleBurn
from comfortkit.runtime.writing import atomic_path, ensure_writable_folder
from comfortkit.subtitling.cue_table import cue_rows, write_cue_table
from comfortkit.subtitling.cues import SubtitleFile
from comfortkit.subtitling.dcdm import write_dcdm
from comfortkit.subtitling.measure import measure_cues
from comfortkit.subtitling.ofs import frame_rate_code, ofs_bytes, read_ofs
from comfortkit.subtitling.placement import MARGIN_PCT, MAX_CUE_JUMP_PCT, PlacedCue, check, place
from comfortkit.subtitling.read import read_subtitles, with_offsets
from comfortkit.subtitling.ttml import write_ttml


@dataclass
class SubtitleResult:
    """What ``comfort subtitles`` did: the analysis, every cue part with its depth and verdict, the files written."""

    analysis: Analysis
    placed: list[PlacedCue]
    rows: list[dict]
    written: list[Path]
    checked: bool
    """True where the depth the file gave was checked (not placed anew)."""
    warnings: list[str]


@dataclass(frozen=True)
class SubtitleJob:
    """A checked ``comfort subtitles`` job (``prepare_subtitles``)."""

    input: Path
    subtitles: SubtitleFile
    out_dir: Path
    source: StereoSource
    settings: AnalysisSettings
    margin_pct: float
    max_jump_pct: float
    move_cues: bool
    check_depth: bool
    offsets_pct: np.ndarray | None
    burn: bool
    output: OutputSettings
    warnings: list[str]

    def analyse(self, on_frame: Callable[[int, int], None] | None = None) -> Analysis:
        return analyze(self.input, self.settings, on_frame=on_frame, source=self.source)

    def place(self, analysis: Analysis, on_frame: Callable[[int, int], None] | None = None) -> list[PlacedCue]:
        """Measure the picture under every cue, then place each cue's depth (or check the depth it has)."""
        measured, errors = measure_cues(
            self.source,
            self.subtitles.cues,
            analysis.frame_count,
            create_matcher(self.settings),
            analysis.search_range_px,
            self.settings.matching_width_px,
            on_frame,
            self.move_cues,
        )
        self.warnings.extend(errors)
        cuts = [shot.start_frame for shot in analysis.shots[1:]]
        fps = self.source.info.fps
        if not self.check_depth:
            return place(
                measured,
                cuts,
                fps,
                analysis.limits,
                self.margin_pct,
                self.max_jump_pct,
                self.move_cues,
                self.source.eye_width_px,
            )
        given = []
        for cue, frames in zip(self.subtitles.cues, (m.frames for m in measured), strict=True):
            if self.offsets_pct is not None:
                inside = np.clip(frames, 0, len(self.offsets_pct) - 1)
                given.append(np.where(frames < len(self.offsets_pct), self.offsets_pct[inside], np.nan))
            else:
                given.append(np.full(len(frames), 0.0 if cue.disparity_pct is None else cue.disparity_pct))
        return check(measured, cuts, fps, analysis.limits, given, self.max_jump_pct)

    def write(self, analysis: Analysis, placed: list[PlacedCue]) -> tuple[list[dict], list[Path]]:
        """The depth files, cues.csv and the report (index.html with a subtitle lane, shots.otio with cue markers)."""
        from comfortkit.report.editor_files import write_editorial
        from comfortkit.report.html import write_html_report

        source, fps = self.source, self.source.info.fps
        rows = cue_rows(placed, source.eye_width_px, source.eye_height_px, analysis.clock)
        written = write_depth_files(placed, fps, analysis.frame_count, self.out_dir, source.info.path.stem)
        written.append(write_cue_table(rows, self.out_dir / "cues.csv"))
        title = f"Subtitles in depth: {source.info.path.name} · {self.subtitles.format} · {analysis.display.describe()}"
        written += write_html_report(analysis, self.out_dir / "report", title, cues=rows)
        written += write_editorial(analysis, self.out_dir / "report", cues=rows)
        return rows, written

    def render(self, placed: list[PlacedCue], frame_count: int, on_frame: Callable[[int], None] | None = None) -> Path:
        """The film re-rendered with the cues burned into both eyes at their depth (same packing, audio, tags)."""
        source = self.source
        packed = default_packing(source)
        path = self.out_dir / f"{self.input.stem}.subtitled.{self.output.container}"
        burn = SubtitleBurn(
            burn_cues(placed, source.eye_width_px, source.eye_height_px),
            (source.eye_width_px, source.eye_height_px),
            packed.stored_eye_size(*packed.frame_size(source.eye_width_px, source.eye_height_px)),
        )
        rerender(
            source,
            FramePlan.unshifted(frame_count),
            path,
            packed,
            None,
            "none",
            EncodeSettings(),
            self.output,
            on_frame=on_frame,
            burn=burn,
        )
        return path


def burn_cues(placed: list[PlacedCue], eye_width_px: int, eye_height_px: int) -> list[BurnCue]:
    """The cue parts as the burn-in draws them: box and font in px of the eye, depth in px at its width."""
    return [
        BurnCue(
            item.frames,
            item.cue.text,
            item.box.px(eye_width_px, eye_height_px),
            max(8, int(round(item.cue.font_size * eye_height_px))),
            item.disparity_pct * eye_width_px / 100.0,
        )
        for item in placed
    ]


def write_depth_files(placed: list[PlacedCue], fps: float, frame_count: int, out_dir: Path, title: str) -> list[Path]:
    """subtitles.ttml, subtitles_dcdm.xml and (at a Blu-ray rate) subtitles.ofs, each written atomically."""
    written = []
    for name, writer in (
        ("subtitles.ttml", lambda path: write_ttml(path, placed, fps)),
        ("subtitles_dcdm.xml", lambda path: write_dcdm(path, placed, fps, title)),
    ):
        with atomic_path(out_dir / name) as temporary:
            writer(temporary)
        written.append(out_dir / name)
    if ofs_rate(fps):
        per_frame = np.full(frame_count, math.nan)
        for item in placed:
            per_frame[item.frames] = item.disparity_pct
        with atomic_path(out_dir / "subtitles.ofs") as temporary:
            temporary.write_bytes(ofs_bytes(per_frame, fps))
        written.append(out_dir / "subtitles.ofs")
    return written


def ofs_rate(fps: float) -> bool:
    """Whether a 3D-plane file can be written at ``fps`` (a Blu-ray 3D rate)."""
    try:
        frame_rate_code(fps)
    except UserError:
        return False
    return True


def subtitles_for(source: StereoSource, path: str | Path) -> SubtitleFile:
    """The cues of ``path`` on ``source``'s picture, checked against its length (a cue after the film's end is a
    UserError, one that runs past it a warning in ``warnings``)."""
    read = read_subtitles(path, source.eye_width_px / source.eye_height_px)
    fps, duration_s = source.info.fps, source.info.frame_count / source.info.fps
    for cue in read.cues:
        if cue.start_s >= duration_s:
            raise UserError(
                f"Cue {cue.number} of '{path}' starts at {cue.start_s:.3f} s, after the film's end "
                f"({duration_s:.3f} s); check that the file belongs to this film and cut."
            )
        if len(cue.frames(fps, source.info.frame_count)) == 0:
            raise UserError(
                f"Cue {cue.number} of '{path}' ({cue.start_s:.3f}-{cue.end_s:.3f} s) is shown on no frame: it is "
                "shorter than a frame."
            )
        if cue.end_s > duration_s + 1 / fps:
            read.warnings.append(
                f"cue {cue.number} ends at {cue.end_s:.3f} s, after the film's end ({duration_s:.3f} s): "
                "measured up to the last frame"
            )
    return read


def prepare_subtitles(
    input: str | Path,
    subtitles: str | Path,
    out: str | Path | None = None,
    *,
    margin_pct: float = MARGIN_PCT,
    max_cue_jump_pct: float = MAX_CUE_JUMP_PCT,
    move_cues: bool = False,
    depth: str | Path | None = None,
    place_anew: bool = False,
    burn: bool = False,
    container: str | None = None,
    cuts: Callable[[StereoSource], tuple[int, ...] | None] | None = None,
    **settings: Any,
) -> SubtitleJob:
    """Check every option and file and open the film before a frame is decoded; create the output folder last.

    ``depth``: a 3D-plane (.ofs) file giving the cues' depth; ``place_anew``: place the cues even where the
    subtitle file gives a depth (else that depth is checked). ``settings``: :class:`AnalysisSettings` fields.
    """
    input = Path(input)
    if not math.isfinite(margin_pct) or margin_pct < 0:
        raise UserError(f"--margin-pct must be a number >= 0, not {margin_pct}.")
    if not math.isfinite(max_cue_jump_pct) or max_cue_jump_pct < 0:
        raise UserError(f"--max-cue-jump-pct must be a number >= 0, not {max_cue_jump_pct}.")
    if place_anew and depth is not None:
        raise UserError("--depth gives the cues a depth to check; --place places them anew: give one of them.")
    out_dir = Path(out) if out is not None else Path(f"{input.stem}.subtitles")
    source = open_stereo(input, settings.get("layout", "auto"), settings.get("right"), settings.get("swap_eyes", False))
    if isinstance(source, PhotoSource):
        raise UserError(f"'{input}' is a stereo photo; subtitles are placed in videos.")
    read = subtitles_for(source, subtitles)
    fps, warnings = source.info.fps, list(read.warnings)
    offsets = None
    if depth is not None:
        offsets_fps, offsets = read_ofs(Path(depth))
        if abs(offsets_fps - fps) > 0.01:
            raise UserError(f"The 3D-plane file '{depth}' is at {offsets_fps:.3f} fps, the film at {fps:.3f} fps.")
        read = with_offsets(read, offsets, fps)
    output = OutputSettings(container or default_container(input))
    if burn:
        packed = default_packing(source)
        check_output(
            input,
            [packed.frame_size(source.eye_width_px, source.eye_height_px)],
            EncodeSettings(),
            output,
            packing=packed,
            same_packing=packed == source.layout,
        )
    if not ofs_rate(fps):
        warnings.append(f"no subtitles.ofs: a 3D-plane file has no code for {fps:.3f} fps (Blu-ray 3D rates only)")
    analysis_settings = AnalysisSettings(
        **{**settings, "cut_frames": cuts(source) if cuts else settings.get("cut_frames")}
    )
    prepare_cache_root(analysis_settings.cache_root)
    ensure_writable_folder(out_dir)
    return SubtitleJob(
        input,
        read,
        out_dir,
        source,
        analysis_settings,
        margin_pct,
        max_cue_jump_pct,
        move_cues,
        read.carries_depth and not place_anew,
        offsets,
        burn,
        output,
        warnings,
    )


def place_subtitles(
    input: str | Path, subtitles: str | Path, out: str | Path | None = None, **options: Any
) -> SubtitleResult:
    """Analyse ``input``, place (or check) the depth of every cue of ``subtitles`` and write what
    ``comfort subtitles`` writes to ``out``; ``options``: those of :func:`prepare_subtitles`."""
    job = prepare_subtitles(input, subtitles, out, **options)
    analysis = job.analyse()
    placed = job.place(analysis)
    rows, written = job.write(analysis, placed)
    if job.burn:
        written.append(job.render(placed, analysis.frame_count))
    return SubtitleResult(analysis, placed, rows, written, job.check_depth, job.warnings)
