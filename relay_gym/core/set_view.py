"""The set observation and the set state (team-size invariant, SPEC.md "Observations"; the
``"set"`` kind of the views), laid out as the "Set" and "Set state" tables of
:mod:`relay_gym.core.observations`: own features and the other drones as an entity set whose
widths own_dim and entity_dim do not depend on K, with the links that succeed now
(``link_a_b``, from the engine's ``link_geometry`` and :mod:`relay_gym.core.comms`)."""

from __future__ import annotations

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.global_view import global_state
from relay_gym.core.observation_fields import (
    JAMMER_STATE_NAMES,
    check_agent,
    drone_block_size,
    drone_fields,
    fill_drone_blocks,
    fill_own_features,
    own_feature_names,
    selected_state,
)


def set_own_names(config: RelayConfig) -> list[str]:
    """Names of drone k's own features in the set observation (the set table)."""
    return own_feature_names(config) + ["self.link_from_sender", "self.link_to_receiver"]


def set_entity_fields(config: RelayConfig) -> list[str]:
    """Field names of one entity (another drone) of the set observation (the set table)."""
    return drone_fields(config, ("dx", "dy")) + ["distance", "link_to_self", "link_from_self"]


def set_own_size(config: RelayConfig) -> int:
    """own_dim: 7 + 4 with the jammer + 2 when directional (independent of K)."""
    return len(set_own_names(config))


def set_entity_size(config: RelayConfig) -> int:
    """entity_dim: 6 + 2 when directional (independent of K)."""
    return len(set_entity_fields(config))


def set_observation_size(config: RelayConfig) -> int:
    """Length of one drone's flat set row: own_dim + (K - 1) entity_dim."""
    return set_own_size(config) + (config.n_agents - 1) * set_entity_size(config)


def set_others(n_agents: int) -> np.ndarray:
    """(K, K - 1) int: row k lists the other drones i != k in ascending index (entity order)."""
    K = n_agents
    idx = np.arange(K)
    return np.array([np.delete(idx, k) for k in range(K)], dtype=np.int64).reshape(K, K - 1)


def set_observation_names(config: RelayConfig, agent: int) -> list[str]:
    """Name of every entry of drone ``agent``'s flat set row (0-based): the own names, then
    ``drone_i.<field>`` for every other drone i in ascending index."""
    agent = check_agent(config, agent)
    names = set_own_names(config)
    for i in set_others(config.n_agents)[agent]:
        names += [f"drone_{int(i)}.{f}" for f in set_entity_fields(config)]
    return names


def _links(engine: RelayEngine, index: np.ndarray | None) -> np.ndarray:
    """(m, K + 1, K + 1) bool link table (tx: sender, drones; rx: drones, receiver): the
    engine's :meth:`~relay_gym.core.engine.RelayEngine.link_success`."""
    ok = engine.link_success()
    return ok if index is None else ok[index]


def set_observations(
    engine: RelayEngine, index: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(own, entities)`` float32 for the games at ``index`` (all if None): own (m, K, own_dim)
    and entities (m, K, K - 1, entity_dim), laid out as the set table.
    Entity j of drone k is drone ``set_others(K)[k, j]`` (ascending index, k left out), so
    renumbering the other drones reorders drone k's entities and nothing else."""
    cfg = engine.config
    state = selected_state(engine, index)
    pos, phi, holds = state[1], state[2], state[3]
    m, K = pos.shape[0], cfg.n_agents
    ok = _links(engine, index)  # (m, 1 + K, K + 1)
    own = np.empty((m, K, set_own_size(cfg)), dtype=np.float32)
    c = fill_own_features(own, cfg, state)
    own[..., c] = ok[:, 0, :K]  # sender -> drone k
    own[..., c + 1] = ok[:, 1:, K]  # drone k -> receiver
    ents = np.empty((m, K, K - 1, set_entity_size(cfg)), dtype=np.float32)
    if K == 1:
        return own, ents
    others = set_others(K)  # (K, K - 1)
    me = np.arange(K)[:, None]
    delta = pos[:, others, :] - pos[:, :, None, :]  # (m, K, K - 1, 2): p_i - p_k
    fill_drone_blocks(ents, cfg, delta, phi[:, others], holds[:, others])
    c = drone_block_size(cfg)
    ents[..., c] = np.sqrt((delta * delta).sum(axis=-1))
    drone_links = ok[:, 1:, :K]  # (m, tx drone, rx drone)
    ents[..., c + 1] = drone_links[:, others, me]  # i -> k
    ents[..., c + 2] = drone_links[:, me, others]  # k -> i
    return own, ents


def set_observation_rows(engine: RelayEngine, index: np.ndarray | None = None) -> np.ndarray:
    """(m, K, set_observation_size) float32: the set observation as one flat row per drone,
    own features first, then the K - 1 entity blocks (the ``"set"`` kind of the views)."""
    own, ents = set_observations(engine, index)
    m, K = own.shape[:2]
    return np.concatenate([own, ents.reshape(m, K, -1)], axis=-1)


def split_set_rows(
    rows: np.ndarray, own_dim: int, entity_dim: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(own, entities)`` of flat set rows (..., own_dim + S entity_dim): (..., own_dim) and
    (..., S, entity_dim); works for numpy arrays and torch tensors alike."""
    extra = rows.shape[-1] - own_dim
    if extra < 0 or extra % entity_dim:
        raise ValueError(
            f"split_set_rows: row length {rows.shape[-1]} is not {own_dim} + S * {entity_dim}"
        )
    own = rows[..., :own_dim]
    ents = rows[..., own_dim:].reshape(*rows.shape[:-1], extra // entity_dim, entity_dim)
    return own, ents


def set_state_globals_size(config: RelayConfig) -> int:
    """Length of the set state's globals: 1 (R) + 4 with the jammer."""
    return 1 + (4 if config.jammer else 0)


def set_state_drone_size(config: RelayConfig) -> int:
    """Length of one drone entity of the set state: 3 + 2 when directional."""
    return drone_block_size(config)


def set_state_names(config: RelayConfig) -> tuple[list[str], list[str]]:
    """(globals names, per-drone field names) of the set state."""
    glob = ["R", *(JAMMER_STATE_NAMES if config.jammer else ())]
    return glob, drone_fields(config, ("x", "y"))


def set_state(
    engine: RelayEngine, index: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(globals, drones)`` float32: the team-size-invariant global state (the set state
    table), (m, 1 [+ 4]) and (m, K, 3 [+ 2]); the same numbers as :func:`global_state`, with
    the drones as a set instead of K fixed slots."""
    cfg = engine.config
    state = global_state(engine, index)
    m, K = state.shape[0], cfg.n_agents
    per = set_state_drone_size(cfg)
    drones = state[:, 1 : 1 + K * per].reshape(m, K, per).copy()
    glob = np.concatenate([state[:, :1], state[:, 1 + K * per :]], axis=1)
    return glob, drones
