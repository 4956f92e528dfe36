"""QC limits between the eyes, with their sources (recipes' ``budget.*`` keys and ``--qc-limit`` override them).

ITU-R Report BT.2293-0 (2013) §3.2.1 Table 8 gives detection / tolerance limits from five-grade
impairment tests on natural HD images: vertical displacement 0.7 % / 1.5 % of the image height,
rotation 0.5° / 1.1°, size 1.2 % / 2.9 %. The limits below are the detection limits; a measure
past them is ``warn``, past FAIL_FACTOR times them (about BT.2293's tolerance limits, 2.1-2.4x
the detection limits) ``fail``. Where no published number exists the value is a house default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from comfortkit.errors import UserError

FAIL_FACTOR = 2.0
"""Past this multiple of a limit a measure fails (BT.2293-0: tolerance ≈ 2.1-2.4 x detection)."""
NOT_3D_FAIL_SHARE = 0.05
"""House default: a shot with more than 5 % of its frames not 3-D fails."""


MEANINGS = {
    "vertical_max_px": (
        "Vertical offset, px at 1080 lines (scaled to the eye height): 0.7 % of H, BT.2293-0 detection limit."
    ),
    "roll_max_deg": "Roll of the right eye, degrees: BT.2293-0 detection limit.",
    "scale_max_pct": "Size mismatch, %: BT.2293-0 detection limit.",
    "luma_ratio_tolerance": (
        "Allowed |luma_ratio - 1| (house default, about 0.14 stop; a beam splitter alone can cost 1.5 stops)."
    ),
    "delta_e_max": (
        "Median CIEDE2000 between matched pixels (house default; clean generated clips measure 1-2, the real "
        "top-bottom clip gvr_congo_TB360 3.1: matching errors and coding add to it)."
    ),
    "sharpness_ratio_tolerance": (
        "Allowed 1 - min(sharpness_ratio, 1 / sharpness_ratio): how much less focus the softer eye may have "
        "(house default; clean generated clips and the real top-bottom clip measure 0.89-1.07, i.e. within 0.11; "
        "a Gaussian blur of the right eye of sigma 0.6 px at the 640 px matching width measures about 0.3, "
        "1.5 px about 0.85; binocular vision largely masks one soft eye, Stelmach et al. 2000)."
    ),
    "eye_delay_max_frames": (
        "Eye delay, frames, past which a shot fails (house default: past half a frame it rounds to a whole "
        "frame; MSU, Ploshkin & Vatolin 2018, put the least noticeable shift at 0.10 frame, below this "
        "measure's resolution)."
    ),
}
"""What each limit bounds and where its value comes from (``comfort recipes show`` prints it)."""


@dataclass(frozen=True)
class QCLimits:
    """Limits of the between-the-eyes measures; MEANINGS says what each is and its source."""

    vertical_max_px: float = 7.6
    roll_max_deg: float = 0.5
    scale_max_pct: float = 1.2
    luma_ratio_tolerance: float = 0.1
    delta_e_max: float = 5.0
    sharpness_ratio_tolerance: float = 0.3
    eye_delay_max_frames: float = 0.5

    def vertical_limit_px(self, eye_height_px: int) -> float:
        """``vertical_max_px`` scaled from 1080 lines to the eye height."""
        return self.vertical_max_px * eye_height_px / 1080.0

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    def overridden(self, assignments: list[str] | dict[str, float]) -> QCLimits:
        """These limits with ``NAME=VALUE`` assignments (or a mapping) applied; each value a positive number."""
        items = assignments.items() if isinstance(assignments, dict) else [_split(a) for a in assignments]
        changes = {}
        for name, value in items:
            if name not in self.names():
                raise UserError(f"Unknown QC limit '{name}'; choose one of: {', '.join(self.names())}.")
            try:
                number = float(value)
            except (TypeError, ValueError):
                number = math.nan
            if not (math.isfinite(number) and number > 0):
                raise UserError(f"QC limit '{name}' must be a positive number, not '{value}'.")
            changes[name] = number
        return replace(self, **changes)


def _split(assignment: str) -> tuple[str, str]:
    name, sign, value = assignment.partition("=")
    if not sign:
        raise UserError(f"--qc-limit takes NAME=VALUE (e.g. roll_max_deg=0.3), not '{assignment}'.")
    return name.strip(), value.strip()
