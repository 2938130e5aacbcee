"""The paper's baseline controller (planner + executor) and the budget derived from it.

Importing this package registers the derived-budget provider with :mod:`relay_gym.core.budget`.
"""

from relay_gym.baseline.derived_budget import derived_budget, derived_budget_coefficients
from relay_gym.baseline.planner import Plan, plan_games
from relay_gym.baseline.policy import BaselinePolicy
from relay_gym.core.budget import register_derived_budget

register_derived_budget(derived_budget)

__all__ = [
    "BaselinePolicy",
    "Plan",
    "derived_budget",
    "derived_budget_coefficients",
    "plan_games",
]
