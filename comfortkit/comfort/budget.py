"""A comfort budget: how far content may come in front of and go behind the screen, in %W.

Every rule turns a display into limits; divergence (``p >= -e``) applies whatever rule is chosen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol

from comfortkit.errors import UserError
from comfortkit.geometry import Display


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

    def tightened_by(self, other: "BudgetLimits") -> "BudgetLimits":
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
    name: str
    description: str

    def limits(self, display: Display) -> BudgetLimits: ...


_RULES: dict[str, Callable[[], BudgetRule]] = {}


def register_rule(cls):
    _RULES[cls.name] = cls
    return cls


def rule_names() -> list[str]:
    _load_rules()
    return list(_RULES)


def create_rule(name: str) -> BudgetRule:
    _load_rules()
    if name not in _RULES:
        raise UserError(f"Unknown budget '{name}'; choose one of: {', '.join(_RULES)}.")
    return _RULES[name]()


def budget_limits(name: str, display: Display) -> BudgetLimits:
    """The named rule's limits on ``display``, tightened by divergence."""
    from comfortkit.comfort.divergence import Divergence

    return create_rule(name).limits(display).tightened_by(Divergence().limits(display))


def _load_rules() -> None:
    from comfortkit.comfort import divergence, one_degree, sky, zone_of_comfort  # noqa: F401
