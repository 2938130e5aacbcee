"""relay-eval entry points: the planner or the baseline with every action replaced by the
nearest discrete action (relay_gym.training.warm_start.discrete_actions), played as the
continuous action that discrete index stands for (docs/game.md, "Actions"). What a discrete learner
that imitated the expert perfectly would do; docs/scaling.md uses it to choose continuous set
actors for the warm start.

    PYTHONPATH=docs/scripts relay-eval --policy planner discretized_expert:planner \\
        discretized_expert:baseline --scenario iso dir --agents 3 9 --n-states 200 --seed 27182
"""

from __future__ import annotations

from typing import Any

import numpy as np

from relay_gym.baseline.policy import BaselinePolicy
from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.planner import PlannerPolicy
from relay_gym.training.warm_start import discrete_actions


class Discretized:
    """``expert``'s actions rounded to the discrete action set (a continuous BatchPolicy)."""

    action_type = "continuous"

    def __init__(self, config: RelayConfig, expert: Any) -> None:
        self.config, self.expert = config, expert
        self.decoder = ActionDecoder(config, "discrete")

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        self.expert.reset_batch(engine, index)

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        raw = np.asarray(self.expert.act_batch(engine), dtype=np.float64)
        dp, dphi = self.decoder.decode(discrete_actions(self.config, raw), engine.n_envs)
        out = np.zeros_like(raw)  # the continuous action of that displacement and turn
        out[..., :2] = dp / self.config.sigma_p
        if dphi is not None:
            out[..., 2] = dphi / self.config.sigma_phi
        return out


def planner(config: RelayConfig, seed: int = 0) -> Discretized:
    return Discretized(config, PlannerPolicy(config))


def baseline(config: RelayConfig, seed: int = 0) -> Discretized:
    return Discretized(config, BaselinePolicy(config))
