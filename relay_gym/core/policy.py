"""The policy protocol shared by the baseline, SB3 models and MARL policies.

A policy plays the centralized game: it sees a whole batch of games through the engine and
returns one joint action per game. The batched form is what the rollout function and the
evaluation harness call; the single-game form (``reset()`` / ``act(obs)``) serves a user stepping
the Gymnasium env by hand, where ``obs`` is the env's global state.

Joint actions are in the env's action format (``relay_gym.core.actions``): continuous (n, K, 2 or 3)
in [-1, 1], or discrete (n, K) integers, as ``action_type`` says.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from relay_gym.core.engine import RelayEngine


@runtime_checkable
class BatchPolicy(Protocol):
    """A policy for a batch of games stepped by one :class:`RelayEngine`."""

    #: "continuous" or "discrete": the format of the actions ``act_batch`` returns.
    action_type: str

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        """Games ``index`` (integer array) of ``engine`` start (or are taken over) now."""
        ...

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        """Joint actions for every game of ``engine`` (rows of ended games are ignored)."""
        ...


class PassivePolicy:
    """Every drone stays and keeps its antenna still (delivers only if the game is trivial)."""

    action_type = "continuous"

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        pass

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        return np.zeros((engine.n_envs, engine.n_agents, engine.config.action_dim))


class RandomPolicy:
    """Uniform continuous actions in [-1, 1], from its own seeded generator."""

    action_type = "continuous"

    def __init__(self, seed: int | None = 0) -> None:
        self.rng = np.random.default_rng(seed)

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        pass

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        shape = (engine.n_envs, engine.n_agents, engine.config.action_dim)
        return self.rng.uniform(-1.0, 1.0, size=shape)
