"""Report pictures: the whole-video depth script (report/depth_script.py), the contact sheets
(report/contact_sheets.py) and the shot sheets (report/shot_sheet.py) of the shots ``--sheets`` picks.

Many shot sheets are drawn by a pool of processes, which also draws the depth script, while this process composes
the contact sheets and writes other report files. This module imports no matplotlib: with a pool, the pictures cost
the calling process no pyplot import (about a second; the pool's processes have it preloaded in the forkserver).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import TYPE_CHECKING

from comfortkit.analysis.result import Analysis
from comfortkit.comfort.scoring import ShotScore
from comfortkit.report import SHEETS
from comfortkit.report.contact_sheets import contact_sheets
from comfortkit.runtime.threads import usable_cores
from comfortkit.runtime.writing import remove_stale_temporaries

if TYPE_CHECKING:
    from comfortkit.report.shot_sheet import ShotSheet

POOL_PRELOAD = ["comfortkit.report.depth_script", "comfortkit.report.shot_sheet"]
"""What the pool's processes import (matplotlib with it), to preload in the forkserver (runtime.pools)."""
SHEETS_PER_WORKER = 8
"""Shot sheets are drawn in a process pool, one worker per this many sheets up to one per core: a worker's start-up
(forking, receiving the analysis, drawing its sheet figure's fixed part) costs about 1.2 s once the forkserver has
imported matplotlib (`comfort analyze` warms it while the film is analysed; 3.4 s cold), a sheet 50-60 ms in one
process (2-core x86_64). A pool of two pays from about 16 sheets: the 36 s clean film's report alone (16 sheets) took
1.65-1.79 s with it against 2.56-3.62 s without, 2026-12-24."""


def sheet_shots(analysis: Analysis, sheets: str) -> list[ShotScore]:
    """The shots that get a full sheet under ``--sheets`` (flagged = warn or fail)."""
    if sheets not in SHEETS:
        raise ValueError(f"sheets must be one of {SHEETS}, not {sheets!r}")
    if sheets == "none":
        return []
    return [s for s in analysis.shots if sheets == "all" or s.verdict != "ok"]


def write_plots(
    analysis: Analysis,
    report_dir: Path,
    sheets: str = "flagged",
    on_shot: Callable[[], None] | None = None,
    meanwhile: Callable[[], list[Path]] | None = None,
) -> list[Path]:
    """depth_script.png, the contact sheet(s), what ``meanwhile()`` writes (other report files) and the shot sheets
    ``sheets`` selects, their paths in that order; ``on_shot()`` after each sheet. With many sheets a pool of
    processes, started first, draws the depth script and the sheets while this process does the rest."""
    report_dir.mkdir(parents=True, exist_ok=True)
    depth_path = report_dir / "depth_script.png"
    jobs = [(shot, report_dir / f"shot_{shot.shot:03d}.png") for shot in sheet_shots(analysis, sheets)]
    workers = min(usable_cores(), len(jobs) // SHEETS_PER_WORKER)
    with contextlib.ExitStack() as stack:
        pooled = _in_pool(stack, analysis, depth_path, jobs, workers) if workers >= 2 else None
        paths = [depth_path, *contact_sheets(analysis, report_dir), *(meanwhile() if meanwhile else [])]
        if pooled is None:
            from comfortkit.report.depth_script import depth_script
            from comfortkit.report.shot_sheet import ShotSheet

            depth_script(analysis, depth_path)
            sheet = ShotSheet(analysis)
            for shot, path in jobs:
                paths.append(sheet.write(shot, path))
                if on_shot:
                    on_shot()
            sheet.close()
        else:
            paths += _finished(pooled, on_shot)
    for stale in set(report_dir.glob("shot_[0-9][0-9][0-9].png")) - set(paths):
        stale.unlink(missing_ok=True)
        remove_stale_temporaries(stale)
    return paths


_POOL_SHEET: ShotSheet | None = None
"""A pool process's sheet figure (with the analysis it is of), made at its start for the analysis it received."""


def _receive_analysis(analysis: Analysis) -> None:
    from comfortkit.report.shot_sheet import ShotSheet

    global _POOL_SHEET
    _POOL_SHEET = ShotSheet(analysis)


def _depth_script_of_received(path: Path) -> Path:
    from comfortkit.report.depth_script import depth_script

    assert _POOL_SHEET is not None  # made by _receive_analysis, the pool's initializer
    return depth_script(_POOL_SHEET.analysis, path)


def _sheet_of_received(shot: ShotScore, path: Path) -> Path:
    assert _POOL_SHEET is not None
    return _POOL_SHEET.write(shot, path)


def _in_pool(
    stack: contextlib.ExitStack, analysis: Analysis, depth_path: Path, jobs: list[tuple[ShotScore, Path]], workers: int
) -> list[Future[Path]]:
    """The depth script, then the shot sheets of ``jobs``, submitted to a pool of ``workers`` processes that
    ``stack`` closes (cancelling those not begun if it is left by an exception)."""
    from comfortkit.runtime.interrupts import deferred
    from comfortkit.runtime.pools import process_pool

    pool = stack.enter_context(process_pool(workers, initializer=_receive_analysis, initargs=(analysis,)))
    with deferred():
        return [pool.submit(_depth_script_of_received, depth_path)] + [
            pool.submit(_sheet_of_received, shot, path) for shot, path in jobs
        ]


def _finished(futures: list[Future[Path]], on_shot: Callable[[], None] | None) -> list[Path]:
    """The shot sheets' paths, in order, once the depth script (``futures[0]``) and every sheet is written;
    ``on_shot()`` as each sheet is."""
    from comfortkit.runtime.interrupts import as_completed

    for future in as_completed(futures):
        future.result()
        if on_shot and future is not futures[0]:
            on_shot()
    return [future.result() for future in futures[1:]]
