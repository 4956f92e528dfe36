"""Sky 3D limits for 46-70" TVs: front 1 %W, behind 2 %W, total 3 %W; brief excursions 2.5 / 4 %W.

Source: BSkyB 3D technical specification (also Nuke Ocula O_DisparityViewer defaults).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from comfortkit.comfort.budget_limits import BudgetLimits

if TYPE_CHECKING:
    from comfortkit.display import Display


class Sky:
    name = "sky"
    description = "Sky 3D: front <= 1 %W, behind <= 2 %W, total <= 3 %W; brief excursions to 2.5 / 4 %W"

    def limits(self, display: Display) -> BudgetLimits:
        return BudgetLimits(self.name, 1.0, 2.0, 3.0, brief_front_max_pct=2.5, brief_behind_max_pct=4.0)
