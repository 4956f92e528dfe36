"""Comfort budgets (one rule per file, listed in ``budget.BUDGET_RULES``), per-frame statistics, per-shot scoring."""

from comfortkit.comfort.budget import BUDGET_RULES, BudgetLimits, budget_limits, create_rule, rule_names

__all__ = ["BUDGET_RULES", "BudgetLimits", "budget_limits", "create_rule", "rule_names"]
