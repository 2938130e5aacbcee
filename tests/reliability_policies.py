"""Broken policies for the reliability tests (``tests.reliability_policies:...``); no game logic.

Each fails in one way a user's entry point can: when it is built, when it is reset, in its first
``act_batch``, later during play, or by returning actions of the wrong shape or NaN.
"""

from __future__ import annotations

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.policy import PassivePolicy


class _Failing(PassivePolicy):
    """Passive, but raises ``RuntimeError`` in ``act_batch`` from call number ``fail_at`` on."""

    def __init__(self, fail_at: int = 1, actions=None) -> None:
        self.calls = 0
        self.fail_at = fail_at
        self.actions = actions

    def act_batch(self, engine) -> np.ndarray:
        self.calls += 1
        if self.calls >= self.fail_at:
            raise RuntimeError("the network exploded")
        return super().act_batch(engine) if self.actions is None else self.actions(engine)


def raises_when_built(config: RelayConfig) -> PassivePolicy:
    raise RuntimeError("weights missing")


def no_arguments() -> PassivePolicy:  # a factory with the wrong signature
    return PassivePolicy()


def raises_in_first_act(config: RelayConfig) -> PassivePolicy:
    return _Failing(fail_at=1)


def raises_in_reset(config: RelayConfig) -> PassivePolicy:
    p = PassivePolicy()

    def reset_batch(engine, index):
        raise KeyError("hidden state")

    p.reset_batch = reset_batch  # type: ignore[method-assign]
    return p


def raises_later(config: RelayConfig) -> PassivePolicy:
    """Fine for its first 3 calls of ``act_batch``, then raises (during play, not in a check)."""
    return _Failing(fail_at=4)


def wrong_shape(config: RelayConfig) -> PassivePolicy:
    """Returns (n, K * 2) actions instead of (n, K, 2)."""
    return _Failing(fail_at=10**9, actions=lambda e: np.zeros((e.n_envs, 2 * e.n_agents)))


def nan_actions(config: RelayConfig) -> PassivePolicy:
    return _Failing(fail_at=10**9, actions=lambda e: np.full((e.n_envs, e.n_agents, 2), np.nan))


class _DiesInAWorker(PassivePolicy):
    def act_batch(self, engine) -> np.ndarray:
        from relay_gym.evaluation import runner

        if runner._IN_WORKER:  # only in the pool: the check in the main process passes
            import os

            os._exit(3)  # as an out-of-memory kill would end it
        return super().act_batch(engine)


def dies_in_a_worker(config: RelayConfig) -> PassivePolicy:
    return _DiesInAWorker()
