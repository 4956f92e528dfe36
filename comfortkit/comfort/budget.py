"""The comfort budget rules by name (``BUDGET_RULES``), and a rule's limits on a display.

A new rule is one file in ``comfort/`` (a class following ``limits.BudgetRule``) and one entry
here. Divergence (``p >= -e``) applies whatever rule is chosen.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from comfortkit.choices import lookup
from comfortkit.comfort.budget_limits import BudgetLimits, BudgetRule
from comfortkit.comfort.divergence import Divergence
from comfortkit.comfort.one_degree import OneDegree
from comfortkit.comfort.sky import Sky
from comfortkit.comfort.zone_of_comfort import ZoneOfComfort

if TYPE_CHECKING:
    from comfortkit.display import Display

BUDGET_RULES: dict[str, type[BudgetRule]] = {rule.name: rule for rule in (Sky, OneDegree, ZoneOfComfort, Divergence)}


def rule_names() -> list[str]:
    return list(BUDGET_RULES)


def create_rule(name: str) -> BudgetRule:
    return lookup(BUDGET_RULES, name, "budget")()


def budget_limits(name: str, display: Display) -> BudgetLimits:
    """The named rule's limits on ``display``, tightened by divergence."""
    return create_rule(name).limits(display).tightened_by(Divergence().limits(display))
