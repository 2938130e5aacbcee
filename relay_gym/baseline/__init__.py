"""The paper's baseline controller (planner + executor) and the budget derived from it.

``resolve_budget(config)`` turns ``budget="derived"`` into the coefficients the engine needs.
"""

from relay_gym.baseline.derived_budget import (
    derived_budget,
    derived_budget_coefficients,
    resolve_budget,
)
from relay_gym.baseline.planner import Plan, plan_games
from relay_gym.baseline.policy import BaselinePolicy

__all__ = [
    "BaselinePolicy",
    "Plan",
    "derived_budget",
    "derived_budget_coefficients",
    "plan_games",
    "resolve_budget",
]
