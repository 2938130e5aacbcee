"""The local observation (the paper's MAPPO view, SPEC.md "Observations"), one row per drone,
laid out as the "Local" table of :mod:`relay_gym.core.observations`."""

from __future__ import annotations

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.observation_fields import (
    drone_block_size,
    drone_fields,
    fill_drone_blocks,
    fill_own_features,
    own_feature_names,
    own_feature_size,
    selected_state,
)


def local_observation_size(config: RelayConfig) -> int:
    """Length of one drone's local (MAPPO) observation: the own features (5 + 4 with the jammer
    + 2 when directional), then K - 1 blocks of 3 (5 when directional)."""
    return own_feature_size(config) + (config.n_agents - 1) * drone_block_size(config)


def local_observation_names(config: RelayConfig) -> list[str]:
    """Name of every entry of the local observation (the same for every drone).

    ``nearest_j`` is the j-th closest other drone (j = 1 is the closest; ties by drone index).
    """
    names = own_feature_names(config)
    for j in range(1, config.n_agents):
        names += [f"nearest_{j}.{field}" for field in drone_fields(config, ("dx", "dy"))]
    return names


def local_observations(engine: RelayEngine, index: np.ndarray | None = None) -> np.ndarray:
    """(n, K, local_observation_size) float32: every drone's local (MAPPO) observation.

    Row [g, k] is drone k of game g (of the games at integer ``index``, all if None)::

        dp_s (2), dp_r (2), [dp_jam (2), v_jam (2)], [cos phi_k, sin phi_k], b_k,
        then for each other drone i by ascending |p_i - p_k| (ties by index):
            dp_i (2), [cos phi_i, sin phi_i], b_i

    with dp_x = p_x - p_k in R_com and v_jam the jammer's displacement per step.
    """
    cfg = engine.config
    state = selected_state(engine, index)
    pos, phi, holds = state[1], state[2], state[3]
    n, K = pos.shape[0], cfg.n_agents
    out = np.empty((n, K, local_observation_size(cfg)), dtype=np.float32)
    c = fill_own_features(out, cfg, state)
    if K == 1:
        return out
    x, y = pos[..., 0], pos[..., 1]  # (n, K)
    dx = x[:, None, :] - x[:, :, None]  # (n, K, K): [g, k, i] = x_i - x_k
    dy = y[:, None, :] - y[:, :, None]
    dist2 = dx * dx + dy * dy
    dist2[:, np.arange(K), np.arange(K)] = -1.0  # drone k itself sorts first, then is dropped
    order = np.argsort(dist2, axis=2, kind="stable")[:, :, 1:]  # (n, K, K - 1)
    n_fields = drone_block_size(cfg)
    blocks = np.empty((n, K, n_fields))  # per drone: x, y, [cos phi, sin phi], b
    fill_drone_blocks(blocks, cfg, pos, phi, holds)
    flat = order + (np.arange(n) * K)[:, None, None]  # (n, K, K - 1) rows of blocks
    gathered = np.take(blocks.reshape(n * K, n_fields), flat, axis=0)  # (n, K, K - 1, F)
    gathered[..., 0:2] -= pos[:, :, None, :]  # p_i - p_k
    out[..., c:] = gathered.reshape(n, K, -1)
    return out
