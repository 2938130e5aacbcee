"""Observations computed from the engine, batched (SPEC.md, "Observations").

Three kinds, chosen in the views by their ``observation`` kwarg; each has a size function and a
names function that names every entry (``observation_names(config, kind, agent)[7]`` says what
index 7 means). Lengths are in R_com, dp_x = p_x - p_k, and every array is float32.

Global state (the centralized env's observation and the input of centralized critics), one row
per game, in this order::

    R
    for each drone k = 0..K-1:  x_k, y_k, [cos phi_k, sin phi_k if directional], b_k
    [jammer x, jammer y, jammer dx, jammer dy   if the jammer is on]

Local (the paper's MAPPO observation), one row per drone k, (n, K, D)::

    dp_s, dp_r, [dp_jam, v_jam if jammer], [cos phi_k, sin phi_k if directional], b_k,
    then for every other drone i by ascending distance from k (ties by index):
        dp_i, [cos phi_i, sin phi_i if directional], b_i

MADDPG (the paper's), one row per drone k (0-based; the paper's k-1 shift with 1-based k)::

    dp_e for e = k+1..K-1, s, r, 0..k-1        (the cyclic order, bases in between)
    b_i  for i = k, k+1..K-1, 0..k-1           (own flag first)
    [dp_jam, v_jam if jammer], [cos phi_i, sin phi_i for i = k, k+1..K-1, 0..k-1 if directional]

Set (team-size invariant, :func:`set_observations`): drone k's own features and the other K - 1
drones as an entity set, two arrays (n, K, own_dim) and (n, K, K - 1, entity_dim)::

    own (per drone k):
        dp_s (2), dp_r (2), [dp_jam (2), v_jam (2) if jammer], [cos phi_k, sin phi_k if
        directional], b_k, link_s_k, link_k_r
    entity (per other drone i, in ascending index i != k):
        dp_i (2), [cos phi_i, sin phi_i if directional], b_i, |dp_i|, link_i_k, link_k_i

``link_a_b`` is 1.0 when a link from a to b succeeds at the current positions, orientations and
jammer (SPEC.md, "Communication": SINR >= SINR_0 (1 - 1e-9), from the engine's
``link_geometry``), else 0.0; s is the sender base, r the receiver base. In the isotropic
jammer-free game link_i_k = link_k_i = [|dp_i| <= R_com]. own_dim = 7 + 4 jammer + 2
directional, entity_dim = 6 + 2 directional: neither depends on K. As one flat row per drone
(the ``"set"`` kind of the views, ``observation_size = own_dim + (K - 1) entity_dim``) the own
features come first, then the K - 1 entity blocks: :func:`split_set_rows` undoes it.

Set state (team-size invariant, for centralized critics, :func:`set_state`): the game's globals
(n, 1 + 4 jammer) = R, [jammer x, y, dx, dy], and one entity per drone (n, K, 3 + 2
directional) = x_k, y_k, [cos phi_k, sin phi_k], b_k.

Antenna and jammer fields are present exactly in the scenarios that have them. The global state
of each drone's game is what the ``"global"`` kind gives every drone.

Where each kind lives: :mod:`relay_gym.core.global_view` (the global state),
:mod:`relay_gym.core.local_view`, :mod:`relay_gym.core.maddpg_view`,
:mod:`relay_gym.core.set_view` (the set observation and the set state), with the field blocks
they share in :mod:`relay_gym.core.observation_fields`. This module picks a kind by name and
keeps every public name of those modules importable from here.
"""

from __future__ import annotations

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.global_view import global_state, global_state_names, global_state_size
from relay_gym.core.local_view import (
    local_observation_names,
    local_observation_size,
    local_observations,
)
from relay_gym.core.maddpg_view import (
    maddpg_observation_names,
    maddpg_observation_size,
    maddpg_observations,
    maddpg_order,
)
from relay_gym.core.observation_fields import check_agent
from relay_gym.core.set_view import (
    set_entity_fields,
    set_entity_size,
    set_observation_names,
    set_observation_rows,
    set_observation_size,
    set_observations,
    set_others,
    set_own_names,
    set_own_size,
    set_state,
    set_state_drone_size,
    set_state_globals_size,
    set_state_names,
    split_set_rows,
)

__all__ = [
    "ALL_OBSERVATION_KINDS",
    "OBSERVATION_KINDS",
    "SET_KIND",
    "agent_observations",
    "check_observation_kind",
    "drone_observations",
    "global_state",
    "global_state_names",
    "global_state_size",
    "local_observation_names",
    "local_observation_size",
    "local_observations",
    "maddpg_observation_names",
    "maddpg_observation_size",
    "maddpg_observations",
    "maddpg_order",
    "observation_names",
    "observation_size",
    "set_entity_fields",
    "set_entity_size",
    "set_observation_names",
    "set_observation_rows",
    "set_observation_size",
    "set_observations",
    "set_others",
    "set_own_names",
    "set_own_size",
    "set_state",
    "set_state_drone_size",
    "set_state_globals_size",
    "set_state_names",
    "split_set_rows",
]

#: Observation kinds whose row layout is fixed by K (the paper's views and the global state).
OBSERVATION_KINDS = ("local", "maddpg", "global")
#: The team-size-invariant kind: own features, then the other drones as an entity set.
SET_KIND = "set"
#: Every observation kind a per-drone view offers (the ``observation`` kwarg of the views).
ALL_OBSERVATION_KINDS = OBSERVATION_KINDS + (SET_KIND,)


def check_observation_kind(kind: object) -> str:
    """The kind if it is "local", "maddpg", "global" or "set"; else a ValueError."""
    if kind not in ALL_OBSERVATION_KINDS:
        raise ValueError(
            f"observation: got {kind!r}; allowed: {' or '.join(map(repr, ALL_OBSERVATION_KINDS))}"
        )
    return str(kind)


def observation_size(config: RelayConfig, kind: str) -> int:
    """Length of one drone's observation of ``kind`` ("local", "maddpg", "global" or "set")."""
    kind = check_observation_kind(kind)
    if kind == "local":
        return local_observation_size(config)
    if kind == "maddpg":
        return maddpg_observation_size(config)
    if kind == SET_KIND:
        return set_observation_size(config)
    return global_state_size(config)


def observation_names(config: RelayConfig, kind: str, agent: int = 0) -> list[str]:
    """Name of every entry of drone ``agent``'s observation of ``kind``.

    Only the MADDPG and set names depend on ``agent``; the local and global names are the same
    for all.
    """
    kind = check_observation_kind(kind)
    check_agent(config, agent)
    if kind == "local":
        return local_observation_names(config)
    if kind == "maddpg":
        return maddpg_observation_names(config, agent)
    if kind == SET_KIND:
        return set_observation_names(config, agent)
    return global_state_names(config)


def agent_observations(
    engine: RelayEngine, kind: str, index: np.ndarray | None = None
) -> np.ndarray:
    """(n, K, observation_size(config, kind)) float32: every drone's observation of ``kind``.

    ``"global"`` gives every drone of a game the same row: the game's global state.
    """
    kind = check_observation_kind(kind)
    if kind == "local":
        return local_observations(engine, index)
    if kind == "maddpg":
        return maddpg_observations(engine, index)
    if kind == SET_KIND:
        return set_observation_rows(engine, index)
    state = global_state(engine, index)  # (n, G)
    return np.repeat(state[:, None, :], engine.n_agents, axis=1)


def drone_observations(
    engine: RelayEngine, kind: str, with_global_state: bool, index: np.ndarray | None = None
) -> np.ndarray:
    """(n, K, D [+ G]) float32: each drone's observation of ``kind``, followed by its game's
    global state when ``with_global_state`` (the input of a shared per-drone policy:
    ``[..., :observation_size]`` is the drone's own part, the rest the global state)."""
    own = agent_observations(engine, kind, index)  # (n, K, D)
    if not with_global_state:
        return own
    state = global_state(engine, index)  # (n, G)
    n, K, D = own.shape
    out = np.empty((n, K, D + state.shape[1]), dtype=np.float32)
    out[..., :D] = own
    out[..., D:] = state[:, None, :]
    return out
