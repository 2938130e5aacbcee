"""The planner: a controller that scores variants of the baseline exactly in the batched engine
and plays the best per state (delivers wherever the baseline does, never a lower V)."""

from relay_gym.planner.candidates import Candidate, candidates, optimal_speed
from relay_gym.planner.policy import PlannerPolicy
from relay_gym.planner.scoring import score_candidates

__all__ = ["Candidate", "PlannerPolicy", "candidates", "optimal_speed", "score_candidates"]
