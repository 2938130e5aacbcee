"""Policies for the entry-point tests (``tests.entry_point_policies:...``); no game logic."""

from __future__ import annotations

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.policy import PassivePolicy


class EastPolicy:
    """Every drone moves +x at full speed (a = (1, 0)); records the seed it was made with."""

    action_type = "continuous"

    def __init__(self, config: RelayConfig, seed: int | None = None) -> None:
        self.config = config
        self.seed = seed

    def reset_batch(self, engine, index) -> None:
        pass

    def act_batch(self, engine) -> np.ndarray:
        a = np.zeros((engine.n_envs, engine.n_agents, self.config.action_dim))
        a[..., 0] = 1.0
        return a


def make_east(config: RelayConfig, seed: int = 0) -> EastPolicy:
    return EastPolicy(config, seed)


def make_passive(config: RelayConfig) -> PassivePolicy:
    return PassivePolicy()


def make_not_a_policy(config: RelayConfig) -> object:
    return object()


class Factories:
    @staticmethod
    def bad_action_type(config: RelayConfig) -> PassivePolicy:
        p = PassivePolicy()
        p.action_type = "joystick"
        return p


NOT_CALLABLE = 3
