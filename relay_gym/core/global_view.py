"""The global state (SPEC.md, "Observations"): one row per game, the centralized env's
observation, the input of centralized critics and the ``"global"`` kind of the per-drone views.
Its layout is the "Global state" table of :mod:`relay_gym.core.observations`."""

from __future__ import annotations

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.observation_fields import (
    JAMMER_STATE_NAMES,
    drone_block_size,
    drone_fields,
    fill_drone_blocks,
    selected_state,
)


def global_state_size(config: RelayConfig) -> int:
    """Length of the global state vector: 1 + K (3, or 5 when directional) + 4 with the jammer."""
    return 1 + config.n_agents * drone_block_size(config) + (4 if config.jammer else 0)


def global_state_names(config: RelayConfig) -> list[str]:
    """Name of every entry of the global state, in order."""
    names = ["R"]
    for k in range(config.n_agents):
        names += [f"drone_{k}.{field}" for field in drone_fields(config, ("x", "y"))]
    if config.jammer:
        names += JAMMER_STATE_NAMES
    return names


def global_state(engine: RelayEngine, index: np.ndarray | None = None) -> np.ndarray:
    """(n, global_state_size) float32: the global state of every game (of the games at integer
    ``index`` when given)."""
    cfg = engine.config
    R, pos, phi, holds, jam_pos, jam_vel = selected_state(engine, index)
    n, K = R.shape[0], engine.n_agents
    per_drone = drone_block_size(cfg)
    out = np.empty((n, global_state_size(cfg)), dtype=np.float32)
    out[:, 0] = R
    fill_drone_blocks(out[:, 1 : 1 + K * per_drone].reshape(n, K, per_drone), cfg, pos, phi, holds)
    if cfg.jammer:
        out[:, -4:-2] = jam_pos
        out[:, -2:] = jam_vel
    return out
