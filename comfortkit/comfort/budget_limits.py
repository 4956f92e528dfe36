"""What a comfort budget rule gives: limits in %W on a display, and the protocol every rule follows."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from comfortkit.display import Display


@dataclass(frozen=True)
class BudgetLimits:
    """Magnitudes in %W (all >= 0): front is ``d > 0``, behind is ``d < 0``; ``inf`` = no limit.

    ``total_max_pct`` bounds ``p99 - p1``; the ``brief_*`` limits allow short excursions
    (Sky 3D) as long as the total stays within ``total_max_pct``.
    """

    rule: str
    front_max_pct: float
    behind_max_pct: float
    total_max_pct: float = math.inf
    brief_front_max_pct: float | None = None
    brief_behind_max_pct: float | None = None

    def tightened_by(self, other: BudgetLimits) -> BudgetLimits:
        """These limits with ``other``'s wherever ``other`` is stricter (e.g. divergence)."""
        return BudgetLimits(
            self.rule,
            min(self.front_max_pct, other.front_max_pct),
            min(self.behind_max_pct, other.behind_max_pct),
            min(self.total_max_pct, other.total_max_pct),
            None if self.brief_front_max_pct is None else min(self.brief_front_max_pct, other.front_max_pct),
            None if self.brief_behind_max_pct is None else min(self.brief_behind_max_pct, other.behind_max_pct),
        )


class BudgetRule(Protocol):
    """A rule is a class with a ``name``, a one-line ``description`` and its limits on a display."""

    name: str
    description: str

    def limits(self, display: Display) -> BudgetLimits: ...
