"""The anaglyph methods by name (``METHODS``): each one's 3x6 matrix, where it comes from, and its space.

Rows are output R, G, B; columns left R, G, B, right R, G, B. Gamma-space methods are FFmpeg's
``stereo3d`` output formats (libavfilter/vf_stereo3d.c, FFmpeg 7+/8/9, checked against its binary in
tests/test_anaglyph.py) as 16.16 fixed-point coefficients on gamma-encoded RGB; ``arcd`` and
``aybd`` were re-derived there from Dubois' published least-squares matrices. ``dubois-linear`` is
Bino's red/cyan Dubois matrix applied in linear light. A new method is one entry here
(``render/anaglyph.py`` mixes any fixed-point or linear matrix). Plain tuples, so that ``comfort
--help`` reads the names without numpy.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AnaglyphMethod:
    """One way to mix two views: a 16.16 fixed-point matrix in gamma space (FFmpeg's ``ffmpeg_name``),
    or a float matrix in linear light."""

    description: str
    fixed_point: tuple[tuple[int, ...], ...] | None = None
    ffmpeg_name: str | None = None
    linear: tuple[tuple[float, ...], ...] | None = None


METHODS: dict[str, AnaglyphMethod] = {
    "dubois": AnaglyphMethod(
        "red/cyan Dubois in gamma space, as FFmpeg stereo3d arcd",
        ffmpeg_name="arcd",
        fixed_point=(
            (29884, 32768, 11534, -2818, -5767, -131),
            (-2621, -2490, -1049, 24773, 48103, -1180),
            (-983, -1376, -328, -4719, -7406, 80347),
        ),
    ),
    "half-color": AnaglyphMethod(
        "red/cyan half colour (left luma in red, right green and blue as they are; arch)",
        ffmpeg_name="arch",
        fixed_point=((19595, 38470, 7471, 0, 0, 0), (0, 0, 0, 0, 65536, 0), (0, 0, 0, 0, 0, 65536)),
    ),
    "gray": AnaglyphMethod(
        "red/cyan gray (BT.601 luma of each eye; arcg)",
        ffmpeg_name="arcg",
        fixed_point=((19595, 38470, 7471, 0, 0, 0), (0, 0, 0, 19595, 38470, 7471), (0, 0, 0, 19595, 38470, 7471)),
    ),
    "green-magenta": AnaglyphMethod(
        "green/magenta Dubois (agmd)",
        ffmpeg_name="agmd",
        fixed_point=(
            (-4063, -10354, -2556, 34669, 46203, 1573),
            (18612, 43778, 9372, -1049, -983, -4260),
            (-983, -1769, 1376, 590, 4915, 61407),
        ),
    ),
    "yellow-blue": AnaglyphMethod(
        "yellow/blue (amber/blue, ColorCode) Dubois (aybd)",
        ffmpeg_name="aybd",
        fixed_point=(
            (69599, -13435, 19595, -1048, -8061, -1114),
            (-1704, 59507, 4456, 393, 4063, -1114),
            (-2490, -11338, 1442, 6160, 12124, 59703),
        ),
    ),
    "dubois-linear": AnaglyphMethod(
        "red/cyan Dubois in linear light, as Bino (about 14/255 from gamma-space dubois)",
        linear=(
            (0.437, 0.449, 0.164, -0.011, -0.032, -0.007),
            (-0.062, -0.062, -0.024, 0.377, 0.761, 0.009),
            (-0.048, -0.050, -0.017, -0.026, -0.093, 1.234),
        ),
    ),
}
"""The methods in the order the help lists them; ``dubois`` is the default of `comfort anaglyph` and of recipes."""
