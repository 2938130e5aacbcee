"""Play a policy on a batch of games through the engine: the one play loop of the project."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import InitialStates
from relay_gym.core.policy import BatchPolicy


def play(
    policy: BatchPolicy,
    engine: RelayEngine,
    rng: np.random.Generator | None = None,
    observe: Callable[[RelayEngine], None] | None = None,
) -> None:
    """Step every game of ``engine`` under ``policy`` (from their current state, after
    ``policy.reset_batch`` for all of them) until each has ended. ``observe(engine)`` is called
    before the first step and after every step (for recording). ``rng`` drives the optional
    transition noise only."""
    n = engine.n_envs
    policy.reset_batch(engine, np.arange(n))
    decoder = ActionDecoder(engine.config, policy.action_type, name="policy action")
    if observe is not None:
        observe(engine)
    while engine.active.any():
        dp, dphi = decoder.decode(policy.act_batch(engine), n)
        engine.step(dp, dphi, rng=rng)
        if observe is not None:
            observe(engine)


def rollout(
    policy: BatchPolicy,
    config: RelayConfig,
    states: InitialStates,
    rng: np.random.Generator | None = None,
    record_positions: bool = False,
) -> dict[str, np.ndarray]:
    """Play ``policy`` from every state of ``states`` until each episode ends.

    Returns the engine's per-episode metrics, one entry per state: ``success`` (bool),
    ``T_del`` (steps; T_max when not delivered), ``D_tot`` (R_com), ``V`` and ``budget``.
    With ``record_positions`` it also returns ``positions`` (T + 1, n, K, 2) and
    ``holders`` (T + 1, n, K) over time, T the longest episode (frozen after each episode's
    end). ``rng`` drives the optional transition noise only.
    """
    n = len(states)
    if n == 0:
        raise ValueError("rollout: states is empty")
    engine = RelayEngine(config, n)
    engine.reset(states)
    positions: list[np.ndarray] = []
    holders: list[np.ndarray] = []

    def record(e: RelayEngine) -> None:
        positions.append(e.pos.copy())
        holders.append(e.holds.copy())

    play(policy, engine, rng=rng, observe=record if record_positions else None)
    metrics = engine.episode_metrics()
    if record_positions:
        metrics["positions"] = np.stack(positions)
        metrics["holders"] = np.stack(holders)
    return metrics
