"""Helpers the commands share: reading a cut list, analysing with a progress bar, warnings on the input."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from rich.markup import escape

from comfortkit.runtime.console import console

if TYPE_CHECKING:
    from rich.progress import Progress

    from comfortkit.analysis.frame_pass import DecodePass
    from comfortkit.analysis.result import Analysis
    from comfortkit.analysis.settings import AnalysisSettings
    from comfortkit.io.source import StereoSource


def read_cuts(path: Path | None, source: StereoSource | None) -> tuple[int, ...] | None:
    """The --cuts file's cut frames, read before anything is decoded (an edit's timecodes mapped with the
    opened ``source``'s rate and start timecode); None without --cuts."""
    from comfortkit.analysis.shots import read_cut_list
    from comfortkit.io.timecode import Clock

    if path is None:
        return None
    clock = Clock.of_file(source.info.fps, source.info.timecode) if source is not None else None
    return tuple(read_cut_list(path, clock))


def analyze_with_progress(
    input: Path,
    settings: AnalysisSettings,
    bar: Progress,
    source: StereoSource | None = None,
    decode_pass: DecodePass | None = None,
) -> Analysis:
    """``analysis.run.analyze`` (of the opened ``source`` if given; ``decode_pass``: segments.SegmentedDecode)
    with a task on the rich progress ``bar``."""
    from comfortkit.analysis.run import analyze as run_analysis

    task = bar.add_task("decoding frames", total=None)  # counts decoded frames, not matched ones
    return run_analysis(
        input,
        settings,
        on_frame=lambda done, total: bar.update(task, completed=done, total=total),
        source=source,
        decode_pass=decode_pass,
    )


def warn_about_input(analysis: Analysis) -> None:
    """Warnings on the input: stereo metadata the pictures contradict, decode errors, missing frames, cut lists."""
    if analysis.source.layout_warning:
        console.print(f"[yellow]warning:[/] {escape(analysis.source.layout_warning)}")
    warn_decode_problems(analysis.decode_errors + analysis.warnings, analysis.missing_frames)


def warn_decode_problems(errors: list[str], missing_frames: list[tuple[int, int]]) -> None:
    """Decode errors and the frame ranges that never decoded, as warnings."""
    for error in errors:
        console.print(f"[yellow]warning:[/] {escape(error)}")
    for first, last in missing_frames:
        console.print(
            f"[yellow]warning:[/] frames {first}–{last} could not be decoded and are missing from the analysis"
        )
