"""The MADDPG observation (the paper's, SPEC.md "Observations"), one row per drone, laid out as
the "MADDPG" table of :mod:`relay_gym.core.observations` (0-based drones: the paper's k-1 shift
with 1-based k)."""

from __future__ import annotations

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.observation_fields import (
    JAMMER_OFFSET_NAMES,
    check_agent,
    fill_jammer_offsets,
    selected_state,
)


def maddpg_observation_size(config: RelayConfig) -> int:
    """Length of one drone's MADDPG observation: 2 (K + 1) + K + 4 with the jammer + 2 K when
    directional."""
    K = config.n_agents
    return 2 * (K + 1) + K + (4 if config.jammer else 0) + (2 * K if config.directional else 0)


def maddpg_order(n_agents: int) -> tuple[np.ndarray, np.ndarray]:
    """The cyclic orders of the MADDPG view, with drones 0-based and bases s = K, r = K + 1.

    Returns ``entities`` (K, K + 1): for drone k, the entities whose offsets it sees, in order
    k+1..K-1, s, r, 0..k-1 (SPEC.md's shift((dp_1..dp_K, dp_s, dp_r) without k; k-1), 1-based);
    and ``drones`` (K, K): the drones whose flags (and antenna fields) it sees, k, k+1..K-1,
    0..k-1 (shift((b_1..b_K); k-1)).
    """
    K = n_agents
    seq = np.arange(K + 2)  # drones 0..K-1, then s = K, r = K + 1
    entities = np.empty((K, K + 1), dtype=np.int64)
    for k in range(K):
        without_k = np.delete(seq, k)  # drones 0..K-1 except k, s, r
        entities[k] = np.roll(without_k, -k)  # move the first k entries to the end
    drones = (np.arange(K)[:, None] + np.arange(K)[None, :]) % K
    return entities, drones


def _entity_name(config: RelayConfig, e: int) -> str:
    """``drone_e``, or ``sender`` / ``receiver`` for the bases e = K / K + 1."""
    K = config.n_agents
    return f"drone_{e}" if e < K else ("sender" if e == K else "receiver")


def maddpg_observation_names(config: RelayConfig, agent: int) -> list[str]:
    """Name of every entry of drone ``agent``'s MADDPG observation (0-based ``agent``).

    The order depends on the drone, so the names do too: ``drone_i.dx`` is p_i - p_agent.
    """
    agent = check_agent(config, agent)
    entities, drones = maddpg_order(config.n_agents)
    names = []
    for e in entities[agent]:
        entity = _entity_name(config, int(e))
        names += [f"{entity}.dx", f"{entity}.dy"]
    names += [f"drone_{int(i)}.has_message" for i in drones[agent]]
    if config.jammer:
        names += JAMMER_OFFSET_NAMES
    if config.directional:
        for i in drones[agent]:
            names += [f"drone_{int(i)}.cos_phi", f"drone_{int(i)}.sin_phi"]
    return names


def maddpg_observations(engine: RelayEngine, index: np.ndarray | None = None) -> np.ndarray:
    """(n, K, maddpg_observation_size) float32: every drone's MADDPG observation.

    Row [g, k] is drone k (0-based) of game g::

        dp_e (2) for e in k+1..K-1, s, r, 0..k-1      (K + 1 offsets, p_e - p_k)
        b_i for i in k, k+1..K-1, 0..k-1              (K flags, own first)
        [dp_jam (2), v_jam (2)]                        (jammer on)
        [cos phi_i, sin phi_i for i in k, k+1..K-1, 0..k-1]   (directional)

    This is SPEC.md's shift(...; k-1) with 1-based k; the jammer and antenna fields are the
    local view's, appended, with the antennas in the flags' cyclic order.
    """
    cfg = engine.config
    R, pos, phi, holds, jam_pos, jam_vel = selected_state(engine, index)
    n, K = pos.shape[0], cfg.n_agents
    entities, drones = maddpg_order(K)
    points = np.zeros((n, K + 2, 2))  # drones, s = (0, 0), r = (R, 0)
    points[:, :K] = pos
    points[:, K + 1, 0] = R
    out = np.empty((n, K, maddpg_observation_size(cfg)), dtype=np.float32)
    m = 2 * (K + 1)
    offsets = out[..., :m].reshape(n, K, K + 1, 2)
    offsets[...] = points[:, entities, :] - pos[:, :, None, :]  # (n, K, K + 1, 2)
    out[..., m : m + K] = holds[:, drones]
    c = m + K
    if cfg.jammer:
        c = fill_jammer_offsets(out, c, pos, jam_pos, jam_vel)
    if cfg.directional:
        antennas = out[..., c:].reshape(n, K, K, 2)
        antennas[..., 0] = np.cos(phi)[:, drones]
        antennas[..., 1] = np.sin(phi)[:, drones]
    return out
