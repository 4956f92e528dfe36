"""Comfort budgets (one rule per file, registered by name), per-frame statistics and per-shot scoring."""

from comfortkit.comfort.budget import BudgetLimits, budget_limits, rule_names, create_rule

__all__ = ["BudgetLimits", "budget_limits", "create_rule", "rule_names"]
