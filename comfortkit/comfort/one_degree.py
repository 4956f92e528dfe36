"""The 1° rule: parallax angle within ±1° (Lambooij et al., JIST 53(3), 2009; 3DC)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from comfortkit.comfort.budget_limits import BudgetLimits

if TYPE_CHECKING:
    from comfortkit.display import Display


class OneDegree:
    name = "one-degree"
    description = "parallax angle within ±1° of the screen plane (Lambooij et al. 2009)"
    max_angle_deg = 1.0

    def limits(self, display: Display) -> BudgetLimits:
        front = float(display.pct_from_parallax_angle_deg(self.max_angle_deg))
        behind = -float(display.pct_from_parallax_angle_deg(-self.max_angle_deg))
        return BudgetLimits(self.name, front, behind)
