"""Shibata et al.'s zone of comfort (JoV 11(8):11, 2011), in diopters.

Focal distance ``D_f = 1/V``; vergence distance ``D_v = 1/Z`` must satisfy
far: ``D_v >= (D_f - T_far) / m_far`` and near: ``D_v <= (D_f - T_near) / m_near``
with m_far = 1.129, T_far = 0.442, m_near = 1.035, T_near = -0.626 (docs/science.md §3).
A far bound at or below 0 D (beyond infinity) leaves only divergence.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from comfortkit.comfort.budget_limits import BudgetLimits

if TYPE_CHECKING:
    from comfortkit.display import Display

M_FAR, T_FAR_D, M_NEAR, T_NEAR_D = 1.129, 0.442, 1.035, -0.626


def comfort_zone_vergence_d(focal_d: float) -> tuple[float, float]:
    """(far, near) vergence limits in diopters for a focal distance in diopters.

    >>> [round(v, 3) for v in comfort_zone_vergence_d(0.4)]
    [-0.037, 0.991]
    """
    return (focal_d - T_FAR_D) / M_FAR, (focal_d - T_NEAR_D) / M_NEAR


class ZoneOfComfort:
    name = "zone-of-comfort"
    description = "Shibata et al. 2011 zone of comfort: vergence-accommodation conflict bounds in diopters"

    def limits(self, display: Display) -> BudgetLimits:
        far_d, near_d = comfort_zone_vergence_d(1.0 / display.viewing_distance_m)
        front = float(display.pct_from_perceived_distance_m(1.0 / near_d))
        behind = math.inf if far_d <= 0 else -float(display.pct_from_perceived_distance_m(1.0 / far_d))
        return BudgetLimits(self.name, front, behind)
