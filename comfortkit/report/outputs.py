"""Every output file of an analysed title: the tables, the report folder, and summary.json last."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from comfortkit.analysis.result import Analysis
from comfortkit.report.editor_files import write_editorial
from comfortkit.report.html import write_html_report
from comfortkit.report.plots import sheet_shots, write_plots
from comfortkit.report.tables import write_summary, write_tables


def output_steps(analysis: Analysis, sheets: str) -> int:
    """How many times ``write_outputs`` calls its ``on_step``: once for the tables, once per shot sheet."""
    return 1 + len(sheet_shots(analysis, sheets))


def write_outputs(
    analysis: Analysis, out_dir: Path, sheets: str = "flagged", on_step: Callable[[], None] | None = None
) -> list[Path]:
    """frames.csv and shots.csv, then report/ (depth script, contact sheets, the shot sheets ``sheets`` selects,
    index.html, shots.otio and markers.edl), then summary.json, whose presence marks a finished run; the paths
    written. ``on_step()`` after the tables and after each shot sheet."""
    written = write_tables(analysis, out_dir)
    if on_step:
        on_step()
    report_dir = out_dir / "report"
    written += write_plots(
        analysis,
        report_dir,
        sheets,
        on_shot=on_step,
        meanwhile=lambda: write_html_report(analysis, report_dir) + write_editorial(analysis, report_dir),
    )
    written.append(write_summary(analysis, out_dir))
    return written
