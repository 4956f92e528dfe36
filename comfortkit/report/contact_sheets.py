"""Contact sheets (report/contact_sheet.png, then _2, ...): every shot's worst frame as a thumbnail under a
verdict-coloured caption, composed from the cached previews with OpenCV, about a millisecond a shot."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from comfortkit.analysis.result import Analysis
from comfortkit.comfort.scoring import ShotScore
from comfortkit.report.figures import VERDICT_COLOURS
from comfortkit.report.png import png_bytes
from comfortkit.runtime.writing import atomic_path

CONTACT_COLUMNS, CONTACT_ROWS = 8, 12
"""Thumbnails per row and rows per contact-sheet page (96 shots a page)."""
CONTACT_CAPTION_PX = 22
"""Height of the verdict-coloured caption strip above each contact-sheet thumbnail."""


def _contact_tile(analysis: Analysis, shot: ShotScore, width: int, height: int) -> np.ndarray:
    """The shot's worst frame (RGB) under a verdict-coloured strip with its number, verdict and p1..p99."""
    import cv2

    caption_px = CONTACT_CAPTION_PX
    tile = np.full((height + caption_px, width, 3), 255, dtype=np.uint8)
    preview = analysis.cache.load_preview(shot.worst_frame)
    if preview is not None:
        tile[caption_px:] = cv2.resize(preview[0], (width, height), interpolation=cv2.INTER_AREA)
    colour = tuple(int(VERDICT_COLOURS[shot.verdict][i : i + 2], 16) for i in (1, 3, 5))
    tile[:caption_px] = colour
    extremes = f" {shot.disp_p1_pct:+.1f}..{shot.disp_p99_pct:+.1f}%W" if math.isfinite(shot.disp_p1_pct) else ""
    cv2.putText(
        tile,
        f"{shot.shot} {shot.verdict.upper()}{extremes}",
        (4, caption_px - 6),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.45,
        (255, 255, 255),
        1,
        cv2.LINE_AA,
    )
    return tile


def contact_sheets(
    analysis: Analysis, report_dir: Path, columns: int = CONTACT_COLUMNS, rows: int = CONTACT_ROWS
) -> list[Path]:
    """Every shot's worst frame as a thumbnail with shot number, verdict colour and p1..p99 (%W), in
    pages of ``columns`` x ``rows``: contact_sheet.png, then contact_sheet_2.png, ..."""

    from comfortkit.analysis.result import PREVIEW_WIDTH_PX

    width = PREVIEW_WIDTH_PX
    height = max(2, int(round(width * analysis.source.eye_height_px / analysis.source.eye_width_px)))
    per_page = columns * rows
    gap = 4
    paths = []
    tile_h, tile_w = height + CONTACT_CAPTION_PX, width
    for page, first in enumerate(range(0, max(1, len(analysis.shots)), per_page), start=1):
        shots = analysis.shots[first : first + per_page]
        across = min(columns, max(1, len(shots)))
        down = max(1, math.ceil(len(shots) / across))
        sheet = np.full((down * (tile_h + gap) + gap, across * (tile_w + gap) + gap, 3), 255, dtype=np.uint8)
        for n, shot in enumerate(shots):  # each tile drawn straight into the page: one page in memory at a time
            y, x = gap + (n // across) * (tile_h + gap), gap + (n % across) * (tile_w + gap)
            sheet[y : y + tile_h, x : x + tile_w] = _contact_tile(analysis, shot, width, height)
        path = report_dir / ("contact_sheet.png" if page == 1 else f"contact_sheet_{page}.png")
        with atomic_path(path) as temporary:
            Path(temporary).write_bytes(png_bytes(sheet))
        paths.append(path)
    return paths
