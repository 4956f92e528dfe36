"""Where a cue sits when its format says little: the box a text of so many lines and characters covers.

House defaults, each from a source:
- the font size is one cell of TTML's default cell grid, 1/15 of the picture height (TTML2 ``ttp:cellResolution``
  initial value 32 x 15; IMSC and EBU-TT-D text is sized in these cells), and a line is 1.25 font sizes high (the
  ``normal`` line height of common fonts);
- a character is 0.6 font sizes wide on average (sans-serif fonts average 0.5-0.55 em; 0.6 keeps the box on the
  generous side: a box too large only measures more picture), plus half a font size of padding each side;
- the text sits centred in the graphics-safe area of EBU R 95: 10 % of the width in from each side, 5 % of the
  height up from the bottom (or down from the top).
"""

from __future__ import annotations

from comfortkit.subtitling.cues import Box

FONT_SIZE = 1 / 15
"""Font size as a fraction of the picture height (one cell of TTML's default 32 x 15 grid)."""
LINE_HEIGHT = 1.25
"""Line height in font sizes."""
CHARACTER_WIDTH = 0.6
"""Mean character advance in font sizes (generous for sans-serif text)."""
SAFE_WIDTH = 0.10
"""Graphics-safe margin, fraction of the width on each side (EBU R 95)."""
SAFE_HEIGHT = 0.05
"""Graphics-safe margin, fraction of the height at the top and bottom (EBU R 95)."""


def text_box(
    text: str,
    aspect: float,
    font_size: float = FONT_SIZE,
    vertical: str = "bottom",
    horizontal: str = "center",
    margin_v: float = SAFE_HEIGHT,
    margin_h: float = SAFE_WIDTH,
) -> Box:
    """The box ``text`` covers on a picture ``aspect`` (width / height) wide: its lines and longest line at
    ``font_size`` (fraction of the height), placed ``vertical`` (bottom, middle, top) and ``horizontal`` (left,
    center, right) within the margins (fractions of the height and width)."""
    lines = text.split("\n") or [""]
    height = min(len(lines) * LINE_HEIGHT * font_size, 1.0 - 2 * margin_v)
    longest = max(len(line) for line in lines)
    width = min((longest * CHARACTER_WIDTH + 1.0) * font_size / aspect, 1.0 - 2 * margin_h)
    y = {"bottom": 1.0 - margin_v - height, "middle": (1.0 - height) / 2, "top": margin_v}[vertical]
    x = {"left": margin_h, "center": (1.0 - width) / 2, "right": 1.0 - margin_h - width}[horizontal]
    return Box(x, y, width, height)
