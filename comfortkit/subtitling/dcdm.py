"""D-Cinema subtitle XML in and out: SMPTE ST 428-7 (``SubtitleReel``, 2010 and 2014 namespaces) and Interop
(``DCSubtitle``) read; ST 428-7:2014 written.

Depth is ``Zposition`` on ``Text`` (Interop: ``ZPosition``), -100..100, default 0: a percentage of the picture
width, negative nearer the viewer, so comfortkit's d = -Zposition. ST 428-7 does not say whether it is the total
parallax or each eye's shift; comfortkit reads and writes it as the total (docs/science.md §9). A depth that moves
within a cue is a ``LoadVariableZ`` of ``z:count`` runs in edit units (as libdcp reads it) that ``VariableZ`` names.
Position: ``Valign``/``Vposition`` (% of the height from that edge), ``Halign``/``Hposition``; the font ``Size`` is in
points of a picture 11 inches high (as DCP renderers draw it).
"""

from __future__ import annotations

import uuid
import xml.etree.ElementTree as et
from collections.abc import Callable
from dataclasses import replace
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

from comfortkit.errors import UserError
from comfortkit.subtitling.box import CHARACTER_WIDTH, LINE_HEIGHT
from comfortkit.subtitling.cues import Box, Cue, SubtitleFile

if TYPE_CHECKING:
    from comfortkit.subtitling.placement import PlacedCue

NAMESPACE_2014 = "http://www.smpte-ra.org/schemas/428-7/2014/DCST"
NAMESPACES = (
    NAMESPACE_2014,
    "http://www.smpte-ra.org/schemas/428-7/2010/DCST",
    "http://www.smpte-ra.org/schemas/428-7/2007/DCST",
)
POINTS_PER_PICTURE_HEIGHT = 11 * 72
DEFAULT_SIZE_PT = 42
"""Interop's and most DCP tools' default font size."""


def is_dcdm(path: Path) -> bool:
    """Whether an .xml file's root element is a D-Cinema ``SubtitleReel`` or ``DCSubtitle``."""
    try:
        for _, element in et.iterparse(path, events=("start",)):
            return element.tag.rsplit("}", 1)[-1] in ("SubtitleReel", "DCSubtitle")
    except et.ParseError:
        return False
    return False


def read_dcdm(path: Path, aspect: float) -> SubtitleFile:
    """The cues of a D-Cinema subtitle file, with their ``Zposition`` (and ``VariableZ``'s first value) as d."""
    try:
        root = et.parse(path).getroot()
    except et.ParseError as error:
        raise UserError(f"{path}, line {error.position[0]}: not well-formed XML ({error.msg}).") from None
    namespace = root.tag[1:].split("}")[0] if root.tag.startswith("{") else ""
    q = (lambda name: f"{{{namespace}}}{name}") if namespace else (lambda name: name)
    interop = root.tag.endswith("DCSubtitle")
    rate = _edit_rate(root, q, interop, path)
    sizes = _font_sizes(root, q)
    cues: list[Cue] = []
    for subtitle in root.iter(q("Subtitle")):
        time_in, time_out = (_seconds(subtitle.get(a, ""), rate, interop, path) for a in ("TimeIn", "TimeOut"))
        variable = {v.get("ID"): v.text or "" for v in subtitle.findall(q("LoadVariableZ"))}
        texts = subtitle.findall(q("Text"))
        lines = ["".join(text.itertext()).strip() for text in texts]
        if not any(lines) or time_out <= time_in:
            continue
        first = texts[0]
        size = sizes.get(first, DEFAULT_SIZE_PT) / POINTS_PER_PICTURE_HEIGHT
        z = _attribute(first, "Zposition")
        if first.get("VariableZ") in variable:
            z = variable[first.get("VariableZ")].split()[0].split(":")[0]
        disparity = None if z is None else -_number(z, "Zposition", path)
        anchor = texts[-1] if (_attribute(texts[-1], "Valign") or "").lower() == "bottom" else first  # the bottom line
        box = _box([t for t in lines if t], anchor, size, aspect, path)
        cues.append(
            Cue(len(cues) + 1, time_in, time_out, "\n".join(t for t in lines if t), box, False, disparity, size)
        )
    cues.sort(key=lambda cue: cue.start_s)
    renumbered = [replace(cue, number=i + 1) for i, cue in enumerate(cues)]
    return SubtitleFile(
        renumbered,
        "Interop DCSubtitle" if interop else "SMPTE ST 428-7",
        carries_depth=any(c.disparity_pct is not None for c in renumbered),
    )


def write_dcdm(path: Path, placed: list[PlacedCue], fps: float, title: str, language: str = "en") -> None:
    """``placed`` as an ST 428-7:2014 subtitle reel at the film's rate: a ``Text`` per line with its ``Zposition``,
    a ``LoadVariableZ``/``VariableZ`` where the depth moves."""
    rate = max(1, round(fps))
    et.register_namespace("", NAMESPACE_2014)
    q = lambda name: f"{{{NAMESPACE_2014}}}{name}"  # noqa: E731
    reel = et.Element(q("SubtitleReel"))
    for name, value in (
        ("Id", f"urn:uuid:{uuid.uuid4()}"),
        ("ContentTitleText", title),
        ("IssueDate", datetime.now(timezone.utc).replace(microsecond=0).isoformat()),
        ("ReelNumber", "1"),
        ("Language", language or "en"),
        ("EditRate", f"{rate} 1"),
        ("TimeCodeRate", str(rate)),
        ("StartTime", "00:00:00:00"),
    ):
        et.SubElement(reel, q(name)).text = value
    listing = et.SubElement(reel, q("SubtitleList"))
    font = et.SubElement(listing, q("Font"), {"Size": str(DEFAULT_SIZE_PT), "Color": "FFFFFFFF"})
    for spot, item in enumerate(placed, start=1):
        subtitle = et.SubElement(
            font,
            q("Subtitle"),
            {"SpotNumber": str(spot), "TimeIn": _timecode(item.start_s, rate), "TimeOut": _timecode(item.end_s, rate)},
        )
        steps = item.depth_steps()
        attributes = {"Zposition": _z(steps[0][2])}
        if len(steps) > 1:
            runs = " ".join(f"{_z(value)}:{max(1, round((end - begin) * rate))}" for begin, end, value in steps)
            et.SubElement(subtitle, q("LoadVariableZ"), {"ID": f"z{spot}"}).text = runs
            attributes["VariableZ"] = f"z{spot}"
        lines = item.cue.text.split("\n")
        bottom = 100 * (1 - item.box.y - item.box.h)
        for index, line in enumerate(lines):
            line_from_bottom = len(lines) - 1 - index
            vposition = bottom + 100 * line_from_bottom * item.box.h / len(lines)
            text = et.SubElement(
                subtitle,
                q("Text"),
                {"Valign": "bottom", "Vposition": f"{vposition:.2f}", "Halign": "center", **attributes},
            )
            text.text = line
    tree = et.ElementTree(reel)
    et.indent(tree)
    tree.write(path, encoding="utf-8", xml_declaration=True)


def _z(disparity_pct: float) -> str:
    """comfortkit's d (%W) as a Zposition (-100..100, negative nearer), 0.01 % steps."""
    return f"{max(-100.0, min(100.0, -disparity_pct)) + 0.0:.2f}"


def _timecode(seconds: float, rate: int) -> str:
    units = int(round(seconds * rate))
    s, e = divmod(units, rate)
    return f"{s // 3600:02d}:{s // 60 % 60:02d}:{s % 60:02d}:{e:02d}"


def _edit_rate(root: et.Element, q: Callable[[str], str], interop: bool, path: Path) -> float:
    """Editable units per second of the reel's timecodes: TimeCodeRate (SMPTE) or 250 ticks (Interop)."""
    if interop:
        return 250.0
    rate = root.find(q("TimeCodeRate"))
    try:
        return (
            float(rate.text) if rate is not None and rate.text else float(root.findtext(q("EditRate"), "24").split()[0])
        )
    except ValueError:
        raise UserError(f"{path}: TimeCodeRate '{rate.text if rate is not None else ''}' is not a number.") from None


def _seconds(timecode: str, rate: float, interop: bool, path: Path) -> float:
    parts = timecode.replace(".", ":").split(":")
    if len(parts) != 4 or not all(p.isdigit() for p in parts):
        raise UserError(f"{path}: '{timecode}' is not a subtitle time (HH:MM:SS:EE).")
    h, m, s, units = (int(p) for p in parts)
    return (h * 60 + m) * 60 + s + units / rate


def _font_sizes(root: et.Element, q: Callable[[str], str]) -> dict[et.Element, float]:
    """Every Text element's font Size (points): that of the nearest enclosing Font that sets one."""
    sizes: dict[et.Element, float] = {}

    def visit(element: et.Element, size: float) -> None:
        if element.tag == q("Font") and element.get("Size"):
            size = float(element.get("Size", size))
        if element.tag == q("Text"):
            sizes[element] = size
        for child in element:
            visit(child, size)

    visit(root, float(DEFAULT_SIZE_PT))
    return sizes


def _attribute(element: et.Element, name: str, default: str | None = None) -> str | None:
    """An attribute by its SMPTE spelling (``Valign``) or its Interop one (``VAlign``)."""
    interop = name[0] + name[1].upper() + name[2:]
    return element.get(name, element.get(interop, default))


def _number(text: str, name: str, path: Path) -> float:
    try:
        return float(text)
    except ValueError:
        raise UserError(f"{path}: {name} '{text}' is not a number.") from None


def _box(lines: list[str], first: et.Element, size: float, aspect: float, path: Path) -> Box:
    """The box the lines cover: the first Text's alignment and position, the lines stacked above its baseline."""
    height = len(lines) * LINE_HEIGHT * size
    width = min((max(len(line) for line in lines) * CHARACTER_WIDTH + 1.0) * size / aspect, 1.0)
    valign, vposition = (
        (_attribute(first, "Valign") or "center").lower(),
        _number(_attribute(first, "Vposition") or "0", "Vposition", path) / 100,
    )
    halign, hposition = (
        (_attribute(first, "Halign") or "center").lower(),
        _number(_attribute(first, "Hposition") or "0", "Hposition", path) / 100,
    )
    if valign == "bottom":
        top = 1 - vposition - height + size * (LINE_HEIGHT - 1)
    elif valign == "top":
        top = vposition
    else:
        top = 0.5 - vposition - height / 2
    left = {"left": hposition, "right": 1 - hposition - width}.get(halign, 0.5 + hposition - width / 2)
    return Box(left, max(0.0, top), width, min(height, 1.0))
