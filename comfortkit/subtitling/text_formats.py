"""SRT, WebVTT and ASS/SSA subtitles through pysubs2, with the place each gives its text.

SRT and WebVTT give no region: the box is estimated (box.py), at the top where a cue carries an ASS alignment tag
for it (``{\\an8}``, common in SRT) and, in WebVTT, on the line its ``line:`` cue setting gives. ASS/SSA give an
alignment (numpad 1-9), margins and a font size in the script's own resolution (``PlayResX``/``PlayResY``, 384 x 288
where the script sets none, as libass assumes); a ``\\pos(x, y)`` override moves the cue there. pysubs2 skips what
it cannot parse, so the timing lines are checked first: a broken one is refused with its line number.
"""

from __future__ import annotations

import re
from pathlib import Path

from comfortkit.errors import UserError
from comfortkit.subtitling.box import FONT_SIZE, LINE_HEIGHT, SAFE_HEIGHT, SAFE_WIDTH, text_box
from comfortkit.subtitling.cues import Box, Cue, SubtitleFile

TEXT_SUFFIXES = {".srt": "srt", ".vtt": "vtt", ".ass": "ass", ".ssa": "ssa"}
TIMESTAMP = r"(\d+:)?\d{1,2}:\d{2}[,.]\d{1,3}"
TIMING_LINE = re.compile(rf"^\s*{TIMESTAMP}\s*-->\s*{TIMESTAMP}(\s.*)?$")
ALIGNMENT_TAG = re.compile(r"\\an([1-9])")
ASS_TIME = re.compile(r"^\d+:\d{2}:\d{2}[.]\d{1,3}$")
VTT_LINE = re.compile(r"\sline:(-?\d+(?:\.\d+)?%?(?:,\w+)?)")
POSITION_TAG = re.compile(r"\\pos\(\s*(-?[\d.]+)\s*,\s*(-?[\d.]+)\s*\)")
LIBASS_PLAY_RES = (384, 288)
"""The script resolution libass assumes where an ASS script sets none."""
VERTICAL = {1: "bottom", 2: "bottom", 3: "bottom", 4: "middle", 5: "middle", 6: "middle", 7: "top", 8: "top", 9: "top"}
HORIZONTAL = {
    1: "left",
    4: "left",
    7: "left",
    2: "center",
    5: "center",
    8: "center",
    3: "right",
    6: "right",
    9: "right",
}


def check_timing_lines(path: Path, text: str) -> None:
    """A UserError naming the first SRT/WebVTT line that holds ``-->`` but is not a timing line, or that follows a
    cue number without being one."""
    lines = text.splitlines()
    for number, line in enumerate(lines, start=1):
        if "-->" in line and not TIMING_LINE.match(line):
            raise UserError(f"{path}, line {number}: '{line.strip()}' is not a timing line (00:00:01,000 --> ...).")
        previous = lines[number - 2].strip() if number > 1 else ""
        blank_before = number < 3 or not lines[number - 3].strip()
        if path.suffix.lower() == ".srt" and previous.isdigit() and blank_before and not TIMING_LINE.match(line):
            raise UserError(
                f"{path}, line {number}: cue {previous} has no timing line (00:00:01,000 --> 00:00:02,000)."
            )


def check_dialogue_lines(path: Path, text: str) -> None:
    """A UserError naming the first ASS/SSA ``Dialogue:`` line whose fields or times cannot be read."""
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.startswith("Dialogue:"):
            continue
        fields = line[len("Dialogue:") :].split(",", 9)
        if len(fields) < 10 or not all(ASS_TIME.match(field.strip()) for field in fields[1:3]):
            raise UserError(
                f"{path}, line {number}: a Dialogue line needs its ten fields, times as H:MM:SS.CC "
                f"('{line.strip()[:60]}')."
            )


def read_text_subtitles(path: Path, aspect: float) -> SubtitleFile:
    """The cues of an SRT, WebVTT or ASS/SSA file on a picture ``aspect`` (width / height) wide."""
    import pysubs2

    kind = TEXT_SUFFIXES[path.suffix.lower()]
    text = path.read_text(encoding="utf-8-sig", errors="replace")
    if kind in ("srt", "vtt"):
        check_timing_lines(path, text)
    else:
        check_dialogue_lines(path, text)
    try:
        subs = pysubs2.SSAFile.from_string(text, format_=kind)
    except Exception as error:  # pysubs2 raises its own errors and ValueError on a malformed file
        raise UserError(f"Cannot read the subtitles '{path}' as {kind.upper()} ({error}).") from None
    play_x, play_y = (
        (float(subs.info.get("PlayResX", LIBASS_PLAY_RES[0])), float(subs.info.get("PlayResY", LIBASS_PLAY_RES[1])))
        if kind in ("ass", "ssa")
        else (0.0, 0.0)
    )
    lines_set = vtt_line_settings(text) if kind == "vtt" else []
    if len(lines_set) == len(subs):  # pysubs2 keeps the file's order: one timing line per event
        for event, line in zip(subs, lines_set, strict=True):
            event.name = line or ""  # carried to the box below (pysubs2 has no field for WebVTT settings)
    cues: list[Cue] = []
    for event in sorted((e for e in subs if not e.is_comment and e.plaintext.strip()), key=lambda e: e.start):
        if event.end <= event.start:
            raise UserError(
                f"{path}: the cue at {event.start / 1000:.3f} s ends at {event.end / 1000:.3f} s, not after it starts."
            )
        plain = event.plaintext.strip()
        alignment, font_size = 2, FONT_SIZE
        margin_v, margin_h = SAFE_HEIGHT, SAFE_WIDTH
        if play_y:
            style = subs.styles.get(event.style) or pysubs2.SSAStyle()
            alignment, font_size = int(style.alignment), style.fontsize / play_y
            margin_v = (event.marginv or style.marginv) / play_y
            margin_h = max(event.marginl or style.marginl, event.marginr or style.marginr) / play_x
        if tag := ALIGNMENT_TAG.search(event.text):
            alignment = int(tag.group(1))
        box = text_box(plain, aspect, font_size, VERTICAL[alignment], HORIZONTAL[alignment], margin_v, margin_h)
        if play_y and (position := POSITION_TAG.search(event.text)):
            box = _anchored(box, float(position.group(1)) / play_x, float(position.group(2)) / play_y, alignment)
        if kind == "vtt" and event.name:
            box = _on_line(box, event.name, font_size)
        cues.append(Cue(len(cues) + 1, event.start / 1000.0, event.end / 1000.0, plain, box, True, None, font_size))
    return SubtitleFile(cues, kind.upper(), carries_depth=False)


def vtt_line_settings(text: str) -> list[str | None]:
    """The ``line:`` cue setting of every WebVTT timing line, in order (None where a cue has none)."""
    found: list[str | None] = []
    for line in text.splitlines():
        if TIMING_LINE.match(line):
            setting = VTT_LINE.search(line)
            found.append(setting.group(1) if setting else None)
    return found


def _on_line(box: Box, line: str, font_size: float) -> Box:
    """``box`` moved to a WebVTT ``line:`` position: a percentage of the height for its top edge, or a line number
    (negative: counted up from the bottom)."""
    line = line.split(",")[0]
    if line.endswith("%"):
        top = float(line[:-1]) / 100
    else:
        number, step = int(line), LINE_HEIGHT * font_size
        top = number * step if number >= 0 else 1 + number * step - box.h + step
    return Box(box.x, min(max(top, 0.0), 1.0 - box.h), box.w, box.h)


def _anchored(box: Box, x: float, y: float, alignment: int) -> Box:
    """``box`` moved so that its anchor point (by the ASS ``alignment``) is at (x, y), fractions of the picture."""
    column, row = (alignment - 1) % 3, (alignment - 1) // 3  # column 0 left; row 0 bottom
    left = x - box.w * column / 2
    top = y - box.h * (1 - row / 2)
    return Box(left, top, box.w, box.h)
