"""TTML / IMSC 1.1 subtitles through ttconv, with ``tts:disparity`` (TTML2 §10.2.20) in and out.

``tts:disparity`` is a length on a region, a percentage of the root container's width: the region is shifted by
+½ of it in the right image and -½ in the left, so a value v gives x_R - x_L = v and comfortkit's d = x_L - x_R =
-v: negative is in front of the screen (docs/science.md §9). A cue whose depth moves is animated with ``<set>``
steps on its region. Regions are written as the boxes comfortkit measured (origin and extent in %), one per cue.
"""

from __future__ import annotations

import logging
import xml.etree.ElementTree as et
from collections.abc import Iterator
from dataclasses import replace
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any

from comfortkit.errors import UserError
from comfortkit.subtitling.box import FONT_SIZE, LINE_HEIGHT, text_box
from comfortkit.subtitling.cues import Box, Cue, SubtitleFile

if TYPE_CHECKING:
    from ttconv import model

    from comfortkit.subtitling.placement import PlacedCue

IMSC_TEXT_PROFILE = "http://www.w3.org/ns/ttml/profile/imsc1.1/text"


def ttml_disparity_pct(disparity_pct: float) -> float:
    """comfortkit's d (%W, + in front) as a ``tts:disparity`` percentage (negative = in front)."""
    return -disparity_pct


def comfortkit_disparity_pct(ttml_pct: float) -> float:
    """A ``tts:disparity`` percentage of the root width as comfortkit's d (%W, + in front)."""
    return -ttml_pct


def read_ttml(path: Path, aspect: float) -> SubtitleFile:
    """The cues of a TTML / IMSC document (times absolute, text in its regions, ``tts:disparity`` as d)."""
    from ttconv.imsc import reader

    try:
        tree = et.parse(path)
    except et.ParseError as error:
        line = error.position[0]
        raise UserError(f"{path}, line {line}: not well-formed XML, so not a TTML document ({error.msg}).") from None
    problems = _LoggedProblems()
    logger = logging.getLogger("ttconv")
    logger.addHandler(problems)
    try:
        document = reader.to_model(tree)
    finally:
        logger.removeHandler(problems)
    if document is None or document.get_body() is None:
        why = problems.messages[0] if problems.messages else "its root is not <tt> or it has no body"
        raise UserError(f"{path}: not a TTML document ({why}).")
    timing = [m for m in problems.messages if any(word in m for word in ("begin", "end", "dur", "time"))]
    if timing:  # ttconv drops a bad time and goes on: the cue would be misplaced in time
        raise UserError(f"{path}: {timing[0]}.")
    size = document.get_px_resolution()
    cues = []
    for paragraph, begin, end in _timed_paragraphs(document.get_body()):
        text = _text(paragraph).strip()
        if not text:
            continue
        if end is None or end <= begin:
            raise UserError(f"{path}: the cue '{text[:40]}' has no end, or ends before it begins.")
        region = paragraph.get_region()
        box, estimated = _region_box(region, text, aspect, (size.width, size.height))
        disparity = region.get_style(_style("Disparity")) if region is not None else None
        carried = (
            None if disparity is None else comfortkit_disparity_pct(_fraction_of_width(disparity, size.width) * 100)
        )
        cues.append(Cue(0, float(begin), float(end), text, box, estimated, carried, FONT_SIZE))
    cues.sort(key=lambda cue: cue.start_s)
    numbered = [replace(cue, number=i + 1) for i, cue in enumerate(cues)]
    return SubtitleFile(numbered, "TTML", carries_depth=any(c.disparity_pct is not None for c in numbered))


def write_ttml(path: Path, placed: list[PlacedCue], fps: float, language: str = "") -> None:
    """``placed`` as an IMSC 1.1 Text Profile document: a region per cue part at its box, its ``tts:disparity``
    (animated with ``<set>`` where the depth moves), times at ``fps``."""
    from ttconv import model
    from ttconv.imsc import writer
    from ttconv.imsc.attributes import TimeExpressionSyntaxEnum
    from ttconv.imsc.config import ContentProfilesSignaling, IMSCWriterConfiguration
    from ttconv.style_properties import CoordinateType, DisplayAlignType, ExtentType, LengthType, TextAlignType

    pct = LengthType.Units.pct
    document = model.ContentDocument()
    document.set_lang(language)
    document.set_content_profiles({IMSC_TEXT_PROFILE})
    body = model.Body(document)
    document.set_body(body)
    division = model.Div(document)
    body.push_child(division)
    for item in placed:
        region = model.Region(f"r{item.cue.number}_{item.part}", document)
        box = item.box
        region.set_style(
            _style("Origin"), CoordinateType(x=LengthType(box.x * 100, pct), y=LengthType(box.y * 100, pct))
        )
        region.set_style(
            _style("Extent"), ExtentType(height=LengthType(box.h * 100, pct), width=LengthType(box.w * 100, pct))
        )
        region.set_style(_style("DisplayAlign"), DisplayAlignType.center)
        region.set_style(_style("TextAlign"), TextAlignType.center)
        steps = item.depth_steps()
        region.set_style(_style("Disparity"), LengthType(round(ttml_disparity_pct(steps[0][2]), 3), pct))
        for begin_s, end_s, value in steps[1:]:
            region.add_animation_step(
                model.DiscreteAnimationStep(
                    _style("Disparity"),
                    Fraction(begin_s - item.start_s).limit_denominator(100000),
                    Fraction(end_s - item.start_s).limit_denominator(100000),
                    LengthType(round(ttml_disparity_pct(value), 3), pct),
                )
            )
        document.put_region(region)
        paragraph = model.P(document)
        paragraph.set_region(region)
        paragraph.set_begin(Fraction(item.start_s).limit_denominator(100000))
        paragraph.set_end(Fraction(item.end_s).limit_denominator(100000))
        for index, line in enumerate(item.cue.text.split("\n")):
            if index:
                paragraph.push_child(model.Br(document))
            span = model.Span(document)
            span.push_child(model.Text(document, line))
            paragraph.push_child(span)
        division.push_child(paragraph)
    config = IMSCWriterConfiguration(
        time_format=TimeExpressionSyntaxEnum.clock_time,
        fps=Fraction(fps).limit_denominator(1001),
        profile_signaling=ContentProfilesSignaling.CONTENT_PROFILES,
    )
    tree = writer.from_model(document, config)
    tree.write(path, encoding="utf-8", xml_declaration=True)


class _LoggedProblems(logging.Handler):
    """The errors ttconv's reader logs (it logs bad values and goes on instead of raising)."""

    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage().rstrip("."))


def _style(name: str) -> Any:
    from ttconv.style_properties import StyleProperties

    return getattr(StyleProperties, name)


def _timed_paragraphs(body: model.Body) -> Iterator[tuple[Any, Fraction, Fraction | None]]:
    """Every ``p`` with its absolute begin and end (s; None where the document gives none)."""
    from ttconv import model

    def visit(
        element: Any, offset: Fraction, parent_end: Fraction | None
    ) -> Iterator[tuple[Any, Fraction, Fraction | None]]:
        begin = element.get_begin()
        start = offset + (begin or 0)
        end = element.get_end()
        stop = offset + end if end is not None else parent_end
        if isinstance(element, model.P):
            yield element, start, stop
            return
        for child in element:
            yield from visit(child, start, stop)

    yield from visit(body, Fraction(0), None)


def _text(paragraph: Any) -> str:
    from ttconv import model

    parts = []
    for node in paragraph.dfs_iterator():
        if isinstance(node, model.Text):
            parts.append(node.get_text())
        elif isinstance(node, model.Br):
            parts.append("\n")
    return "".join(parts)


def _fraction_of_width(length: Any, width_px: int) -> float:
    """A TTML length along the width as a fraction of the root container's width."""
    units = length.units.value
    if units in ("%", "rw"):
        return length.value / 100.0
    if units == "px":
        return length.value / width_px
    raise UserError(f"A tts:disparity in '{units}' cannot be read: give it in %, rw or px.")


def _region_box(region: Any, text: str, aspect: float, size_px: tuple[int, int]) -> tuple[Box, bool]:
    """The box the text covers inside ``region`` (its lines at the region's display alignment, the region's full
    width); a box estimated at the usual place where there is no region."""
    if region is None or region.get_style(_style("Origin")) is None or region.get_style(_style("Extent")) is None:
        return text_box(text, aspect), True
    origin, extent = region.get_style(_style("Origin")), region.get_style(_style("Extent"))

    def fraction(length: Any, axis: int) -> float:
        """A length along the width (axis 0) or height (1) as a fraction of it: %, rw/rh or px (ttconv refuses
        cells in an origin or extent, as IMSC does)."""
        units = length.units.value
        return length.value / 100.0 if units in ("%", "rw", "rh") else length.value / size_px[axis]

    x, y = fraction(origin.x, 0), fraction(origin.y, 1)
    w, h = fraction(extent.width, 0), fraction(extent.height, 1)
    lines_h = min(h, (text.count("\n") + 1) * LINE_HEIGHT * FONT_SIZE)
    align = region.get_style(_style("DisplayAlign"))
    where = "before" if align is None else align.value
    top = {"before": y, "center": y + (h - lines_h) / 2, "after": y + h - lines_h}[where]
    return Box(x, top, w, lines_h), False
