"""Play a policy on a batch of initial states through the engine and collect the metrics."""

from __future__ import annotations

import numpy as np

from relay_gym.actions import ActionDecoder
from relay_gym.config import RelayConfig
from relay_gym.engine import RelayEngine
from relay_gym.initial_states import InitialStates
from relay_gym.policy import BatchPolicy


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
    With ``record_positions`` it also returns ``positions`` (T_max + 1, n, K, 2) and
    ``holders`` (T_max + 1, n, K) over time (frozen after each episode's end).
    ``rng`` drives the optional transition noise only.
    """
    n = len(states)
    if n == 0:
        raise ValueError("rollout: states is empty")
    engine = RelayEngine(config, n)
    engine.reset(states)
    policy.reset_batch(engine, np.arange(n))
    decoder = ActionDecoder(config, policy.action_type, name="policy action")
    positions, holders = [engine.pos.copy()], [engine.holds.copy()]
    while engine.active.any():
        dp, dphi = decoder.decode(policy.act_batch(engine), n)
        engine.step(dp, dphi, rng=rng)
        if record_positions:
            positions.append(engine.pos.copy())
            holders.append(engine.holds.copy())
    metrics = engine.episode_metrics()
    if record_positions:
        metrics["positions"] = np.stack(positions)
        metrics["holders"] = np.stack(holders)
    return metrics
