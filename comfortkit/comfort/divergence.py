"""Divergence: behind-screen separation wider than the eyes (``p < -e``) forces the eyes apart."""

from __future__ import annotations

import math

from comfortkit.comfort.budget import BudgetLimits, register_rule
from comfortkit.geometry import Display


@register_rule
class Divergence:
    name = "divergence"
    description = "only the hard geometric limit: behind-screen separation at most the eye separation (p >= -e)"

    def limits(self, display: Display) -> BudgetLimits:
        return BudgetLimits(self.name, math.inf, display.divergence_pct)
