"""Catalogues: many titles in one ``comfort analyze`` (several inputs, a folder of videos, or a manifest CSV).

Each title gets its own output folder under ``--out``; ``catalogue.csv`` has one row per title. A title
whose folder holds a complete ``summary.json`` (written last by ``comfort analyze``) is finished and is
skipped on a rerun.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, replace
from pathlib import Path

from comfortkit.errors import UserError
from comfortkit.runtime.writing import write_text_atomic

MANIFEST_COLUMNS = ("path", "right", "layout", "display", "budget", "cuts")
"""A manifest's columns: ``path`` is required, the others may be left empty (the command's options apply)."""
VIDEO_SUFFIXES = (".mp4", ".mov", ".m4v", ".mkv", ".webm", ".avi", ".ts", ".m2ts", ".mts", ".mxf")
"""The files of a folder that are titles."""
CATALOGUE_COLUMNS = (
    "title",
    "input",
    "duration_s",
    "shots",
    "ok_shots",
    "warn_shots",
    "fail_shots",
    "verdict",
    "worst_shot",
    "worst_reason",
)


@dataclass(frozen=True)
class Title:
    """One film of a catalogue: its output folder's ``name`` and what the manifest sets for it (None: the options)."""

    name: str
    path: Path
    right: Path | None = None
    layout: str | None = None
    display: str | None = None
    budget: str | None = None
    cuts: Path | None = None


def read_titles(inputs: list[Path]) -> list[Title] | None:
    """The titles of several inputs, a folder of videos or a manifest (.csv); None for one plain input (a video,
    a photo or a folder without videos)."""
    if len(inputs) == 1 and inputs[0].suffix.lower() == ".csv":
        titles = read_manifest(inputs[0])
    elif len(inputs) == 1 and inputs[0].is_dir():
        files = [p for p in sorted(inputs[0].iterdir()) if p.is_file()]
        titles = [Title(p.stem, p) for p in files if p.suffix.lower() in VIDEO_SUFFIXES]
        if not titles:
            return None  # a folder of stereo photos is one title (the photo reader refuses an empty one)
    elif len(inputs) > 1:
        titles = [Title(p.stem, p) for p in inputs]
    else:
        return None
    return _named_apart(titles)


def read_manifest(path: Path) -> list[Title]:
    """Titles from a CSV with a header (MANIFEST_COLUMNS; paths relative to the manifest's folder)."""
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as error:
        raise UserError(f"Cannot read manifest '{path}' ({error.strerror or error}).") from None
    except UnicodeDecodeError:
        raise UserError(f"Manifest '{path}' is not UTF-8 text.") from None
    reader = csv.DictReader(io.StringIO(text))
    header = [h.strip() for h in reader.fieldnames or []]
    unknown = [h for h in header if h not in MANIFEST_COLUMNS]
    if "path" not in header or unknown:
        raise UserError(
            f"Manifest '{path}' needs a header of {', '.join(MANIFEST_COLUMNS)} (path required)"
            + (f"; unknown columns: {', '.join(unknown)}." if unknown else ".")
        )
    titles = []
    for line, row in enumerate(reader, start=2):
        values = {k.strip(): (v or "").strip() for k, v in row.items() if k is not None}
        if not values.get("path"):
            raise UserError(f"Line {line} of manifest '{path}' has no path.")
        paths = {k: path.parent / values[k] if values.get(k) else None for k in ("path", "right", "cuts")}
        for column, file in paths.items():
            if file is not None and not file.exists():
                raise UserError(f"Line {line} of manifest '{path}': {column} '{file}' does not exist.")
        video = paths["path"]
        assert video is not None  # the row has a path (checked above)
        titles.append(
            Title(
                video.stem,
                video,
                paths["right"],
                values.get("layout") or None,
                values.get("display") or None,
                values.get("budget") or None,
                paths["cuts"],
            )
        )
    if not titles:
        raise UserError(f"Manifest '{path}' lists no title.")
    return titles


def _named_apart(titles: list[Title]) -> list[Title]:
    """Output folder names made unique (a second 'film' becomes 'film-2')."""
    seen: dict[str, int] = {}
    named = []
    for title in titles:
        seen[title.name] = seen.get(title.name, 0) + 1
        named.append(title if seen[title.name] == 1 else replace(title, name=f"{title.name}-{seen[title.name]}"))
    return named


def finished_summary(out_dir: Path) -> dict | None:
    """The title's summary.json if its run finished (the file is complete JSON with its shots), else None."""
    path = out_dir / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return summary if isinstance(summary, dict) and "shots" in summary else None


def made_as_wanted(summary: dict, out_dir: Path, wanted: dict, cut_list: Path | None) -> bool:
    """Whether a finished title's run used the ``wanted`` settings (``AnalysisSettings.record()``) and its
    ``cut_list`` has not changed since; otherwise the title is analysed again."""
    if summary.get("settings") != wanted:
        return False
    written = (out_dir / "summary.json").stat().st_mtime
    return cut_list is None or not cut_list.exists() or cut_list.stat().st_mtime <= written


def catalogue_row(title: Title, summary: dict) -> dict:
    """One title's row of catalogue.csv from its summary.json."""
    from comfortkit.comfort.scoring import VERDICTS

    shots = summary["shots"]
    video = summary["video"]
    worst = max(shots, key=lambda s: VERDICTS.index(s["verdict"]), default=None)  # the first of the worst
    counts = summary["counts"]
    return {
        "title": title.name,
        "input": summary["input"],
        "duration_s": round(video["frame_count"] / video["fps"], 3),
        "shots": len(shots),
        "ok_shots": counts.get("ok", 0),
        "warn_shots": counts.get("warn", 0),
        "fail_shots": counts.get("fail", 0),
        "verdict": summary["verdict"],
        "worst_shot": worst["shot"] if worst and worst["verdict"] != "ok" else "",
        "worst_reason": "; ".join(worst["reasons"]) if worst and worst["verdict"] != "ok" else "",
    }


def write_catalogue(rows: list[dict], out_dir: Path) -> Path:
    """catalogue.csv, atomically."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CATALOGUE_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    path = out_dir / "catalogue.csv"
    write_text_atomic(path, buffer.getvalue())
    return path
