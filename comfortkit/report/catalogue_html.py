"""catalogue.html: catalogue.csv's rows as one self-contained page, each title linked to its report/index.html.

The table is written here as HTML (every text escaped, every link percent-encoded and relative), so the page
reads without script, from file:// and with no network; the template's inline script only sorts it by a
clicked column (catalogue.html).
"""

from __future__ import annotations

from html import escape
from importlib import resources
from pathlib import Path
from urllib.parse import quote

from comfortkit.comfort.scoring import VERDICTS
from comfortkit.runtime.writing import write_text_atomic

REPORT_PAGE = Path("report") / "index.html"
"""A title's HTML report, under its output folder."""


def _cell(html: str | int, sort: float | None = None, cls: str = "") -> str:
    """A table cell of ``html`` (escaped already), sorted by the number ``sort`` where given, else by its text."""
    attributes = (f' class="{cls}"' if cls else "") + ("" if sort is None else f' data-sort="{sort}"')
    return f"<td{attributes}>{html}</td>"


def _row(row: dict, out_dir: Path) -> str:
    """One title's table row; its report linked where it exists."""
    report = out_dir / row["title"] / REPORT_PAGE
    href = escape(quote(f"{row['title']}/{REPORT_PAGE.as_posix()}"))
    name = escape(row["title"])
    worst = escape(str(row["worst_shot"]))
    cells = [
        _cell(f'<a href="{href}">{name}</a>' if report.exists() else name, cls="text"),
        _cell(escape(row["input"]), cls="text input"),
        _cell(f"{row['duration_s']:.1f}", sort=row["duration_s"]),
        _cell(row["shots"]),
        _cell(row["ok_shots"]),
        _cell(row["warn_shots"]),
        _cell(row["fail_shots"]),
        _cell(f'<span class="badge v-{row["verdict"]}">{row["verdict"]}</span>', sort=VERDICTS.index(row["verdict"])),
        _cell(
            f'<a href="{href}#shot-{worst}">{worst}</a>' if worst and report.exists() else worst,
            sort=row["worst_shot"] if worst else -1,
        ),
        _cell(escape(row["worst_reason"]), cls="text reasons"),
    ]
    return f"<tr>{''.join(cells)}</tr>"


def catalogue_page(rows: list[dict], out_dir: Path) -> str:
    """The page of catalogue.csv's ``rows`` (catalogue.CATALOGUE_COLUMNS), links relative to ``out_dir``."""
    verdicts = [row["verdict"] for row in rows]
    totals = "".join(f'<span class="badge v-{v}">{verdicts.count(v)} {v}</span>' for v in VERDICTS)
    minutes, seconds = divmod(round(sum(row["duration_s"] for row in rows)), 60)
    shots = sum(row["shots"] for row in rows)
    duration = f"{minutes // 60}:{minutes % 60:02d}:{seconds:02d}"
    summary = f"{len(rows)} titles, {duration} (h:mm:ss), {shots} shots; titles by verdict {totals}"
    template = resources.files("comfortkit.report").joinpath("catalogue.html").read_text(encoding="utf-8")
    body = "\n".join(_row(row, out_dir) for row in rows)
    return template.replace("<!--SUMMARY-->", summary, 1).replace("<!--ROWS-->", body, 1)


def write_catalogue_html(rows: list[dict], out_dir: Path) -> Path:
    """out_dir/catalogue.html, atomically."""
    path = out_dir / "catalogue.html"
    write_text_atomic(path, catalogue_page(rows, out_dir))
    return path
