"""Comfort budgets (one rule per file, listed by name in ``budget.BUDGET_RULES``), per-frame statistics and per-shot scoring."""

from comfortkit.comfort.budget import BUDGET_RULES, BudgetLimits, budget_limits, create_rule, rule_names

__all__ = ["BUDGET_RULES", "BudgetLimits", "budget_limits", "create_rule", "rule_names"]
