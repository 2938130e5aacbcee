"""Observations computed from the engine, batched (SPEC.md, "Observations").

Global state (the centralized env's observation and the input of centralized critics), float32,
one row per game, in this order::

    R
    for each drone k = 0..K-1:  x_k, y_k, [cos phi_k, sin phi_k if directional], b_k
    [jammer x, jammer y, jammer dx, jammer dy   if the jammer is on]

Antenna and jammer fields are present exactly in the scenarios that have them.
:func:`global_state_names` names every entry.
"""

from __future__ import annotations

import numpy as np

from relay_gym.config import RelayConfig
from relay_gym.engine import RelayEngine


def global_state_size(config: RelayConfig) -> int:
    """Length of the global state vector."""
    per_drone = 5 if config.directional else 3
    return 1 + config.n_agents * per_drone + (4 if config.jammer else 0)


def global_state_names(config: RelayConfig) -> list[str]:
    """Name of every entry of the global state, in order."""
    names = ["R"]
    for k in range(config.n_agents):
        names += [f"drone_{k}.x", f"drone_{k}.y"]
        if config.directional:
            names += [f"drone_{k}.cos_phi", f"drone_{k}.sin_phi"]
        names.append(f"drone_{k}.has_message")
    if config.jammer:
        names += ["jammer.x", "jammer.y", "jammer.dx", "jammer.dy"]
    return names


def global_state(engine: RelayEngine) -> np.ndarray:
    """(n, global_state_size) float32: the global state of every game."""
    cfg = engine.config
    n, K = engine.n_envs, engine.n_agents
    per_drone = 5 if cfg.directional else 3
    out = np.empty((n, global_state_size(cfg)), dtype=np.float32)
    out[:, 0] = engine.R
    drones = out[:, 1 : 1 + K * per_drone].reshape(n, K, per_drone)
    drones[..., 0:2] = engine.pos
    if cfg.directional:
        drones[..., 2] = np.cos(engine.phi)
        drones[..., 3] = np.sin(engine.phi)
    drones[..., -1] = engine.holds
    if cfg.jammer:
        out[:, -4:-2] = engine.jam_pos
        out[:, -2:] = engine.jam_vel
    return out
