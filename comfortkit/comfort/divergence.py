"""Divergence: behind-screen separation wider than the eyes (``p < -e``) forces the eyes apart."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from comfortkit.comfort.budget_limits import BudgetLimits

if TYPE_CHECKING:
    from comfortkit.display import Display


class Divergence:
    name = "divergence"
    description = "only the hard geometric limit: behind-screen separation at most the eye separation (p >= -e)"

    def limits(self, display: Display) -> BudgetLimits:
        return BudgetLimits(self.name, math.inf, display.divergence_pct)
