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
"""

from __future__ import annotations

import numpy as np

from relay_gym.core.comms import link_succeeds
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine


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


def global_state(engine: RelayEngine, index: np.ndarray | None = None) -> np.ndarray:
    """(n, global_state_size) float32: the global state of every game (of the games at integer
    ``index`` when given)."""
    cfg = engine.config
    R, pos, phi, holds, jam_pos, jam_vel = _selected(engine, index)
    n, K = R.shape[0], engine.n_agents
    per_drone = 5 if cfg.directional else 3
    out = np.empty((n, global_state_size(cfg)), dtype=np.float32)
    out[:, 0] = R
    drones = out[:, 1 : 1 + K * per_drone].reshape(n, K, per_drone)
    drones[..., 0:2] = pos
    if cfg.directional:
        drones[..., 2] = np.cos(phi)
        drones[..., 3] = np.sin(phi)
    drones[..., -1] = holds
    if cfg.jammer:
        out[:, -4:-2] = jam_pos
        out[:, -2:] = jam_vel
    return out


# ---------------------------------------------------------------------- per-drone observations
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


def _other_fields(config: RelayConfig) -> list[str]:
    """Fields of another drone's block in the local view."""
    return ["dx", "dy"] + (["cos_phi", "sin_phi"] if config.directional else []) + ["has_message"]


def local_observation_size(config: RelayConfig) -> int:
    """Length of one drone's local (MAPPO) observation."""
    own = 4 + (4 if config.jammer else 0) + (2 if config.directional else 0) + 1
    return own + (config.n_agents - 1) * len(_other_fields(config))


def local_observation_names(config: RelayConfig) -> list[str]:
    """Name of every entry of the local observation (the same for every drone).

    ``nearest_j`` is the j-th closest other drone (j = 1 is the closest; ties by drone index).
    """
    names = ["sender.dx", "sender.dy", "receiver.dx", "receiver.dy"]
    if config.jammer:
        names += ["jammer.dx", "jammer.dy", "jammer.vx", "jammer.vy"]
    if config.directional:
        names += ["self.cos_phi", "self.sin_phi"]
    names.append("self.has_message")
    for j in range(1, config.n_agents):
        names += [f"nearest_{j}.{field}" for field in _other_fields(config)]
    return names


def maddpg_observation_size(config: RelayConfig) -> int:
    """Length of one drone's MADDPG observation."""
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
    K = config.n_agents
    return f"drone_{e}" if e < K else ("sender" if e == K else "receiver")


def maddpg_observation_names(config: RelayConfig, agent: int) -> list[str]:
    """Name of every entry of drone ``agent``'s MADDPG observation (0-based ``agent``).

    The order depends on the drone, so the names do too: ``drone_i.dx`` is p_i - p_agent.
    """
    K = config.n_agents
    _check_agent(config, agent)
    entities, drones = maddpg_order(K)
    names = []
    for e in entities[agent]:
        names += [f"{_entity_name(config, int(e))}.dx", f"{_entity_name(config, int(e))}.dy"]
    names += [f"drone_{int(i)}.has_message" for i in drones[agent]]
    if config.jammer:
        names += ["jammer.dx", "jammer.dy", "jammer.vx", "jammer.vy"]
    if config.directional:
        for i in drones[agent]:
            names += [f"drone_{int(i)}.cos_phi", f"drone_{int(i)}.sin_phi"]
    return names


def _check_agent(config: RelayConfig, agent: object) -> int:
    K = config.n_agents
    if isinstance(agent, bool) or not isinstance(agent, (int, np.integer)) or not 0 <= agent < K:
        raise ValueError(f"agent: got {agent!r}; allowed: an integer in 0..{K - 1}")
    return int(agent)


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
    _check_agent(config, agent)
    if kind == "local":
        return local_observation_names(config)
    if kind == "maddpg":
        return maddpg_observation_names(config, agent)
    if kind == SET_KIND:
        return set_observation_names(config, agent)
    return global_state_names(config)


def _selected(engine: RelayEngine, index: np.ndarray | None) -> tuple[np.ndarray, ...]:
    """(R, pos, phi, holds, jam_pos, jam_vel) of the games at ``index`` (all if None)."""
    arrays = (engine.R, engine.pos, engine.phi, engine.holds, engine.jam_pos, engine.jam_vel)
    if index is None:
        return arrays
    return tuple(a[index] for a in arrays)


def local_observations(engine: RelayEngine, index: np.ndarray | None = None) -> np.ndarray:
    """(n, K, local_observation_size) float32: every drone's local (MAPPO) observation.

    Row [g, k] is drone k of game g (of the games at integer ``index``, all if None)::

        dp_s (2), dp_r (2), [dp_jam (2), v_jam (2)], [cos phi_k, sin phi_k], b_k,
        then for each other drone i by ascending |p_i - p_k| (ties by index):
            dp_i (2), [cos phi_i, sin phi_i], b_i

    with dp_x = p_x - p_k in R_com and v_jam the jammer's displacement per step.
    """
    cfg = engine.config
    R, pos, phi, holds, jam_pos, jam_vel = _selected(engine, index)
    n, K = pos.shape[0], cfg.n_agents
    out = np.empty((n, K, local_observation_size(cfg)), dtype=np.float32)
    out[..., 0:2] = -pos  # p_s = (0, 0)
    out[..., 2] = R[:, None] - pos[..., 0]
    out[..., 3] = -pos[..., 1]
    c = 4
    if cfg.jammer:
        out[..., 4:6] = jam_pos[:, None, :] - pos
        out[..., 6:8] = jam_vel[:, None, :]
        c = 8
    if cfg.directional:
        cos_phi, sin_phi = np.cos(phi), np.sin(phi)  # (n, K)
        out[..., c] = cos_phi
        out[..., c + 1] = sin_phi
        c += 2
    out[..., c] = holds
    c += 1
    if K == 1:
        return out
    x, y = pos[..., 0], pos[..., 1]  # (n, K)
    dx = x[:, None, :] - x[:, :, None]  # (n, K, K): [g, k, i] = x_i - x_k
    dy = y[:, None, :] - y[:, :, None]
    dist2 = dx * dx + dy * dy
    dist2[:, np.arange(K), np.arange(K)] = -1.0  # drone k itself sorts first, then is dropped
    order = np.argsort(dist2, axis=2, kind="stable")[:, :, 1:]  # (n, K, K - 1)
    n_fields = 5 if cfg.directional else 3
    fields = np.empty((n, K, n_fields))  # per drone: x, y, [cos phi, sin phi], b
    fields[..., 0:2] = pos
    if cfg.directional:
        fields[..., 2] = cos_phi
        fields[..., 3] = sin_phi
    fields[..., -1] = holds
    flat = order + (np.arange(n) * K)[:, None, None]  # (n, K, K - 1) rows of fields
    gathered = np.take(fields.reshape(n * K, n_fields), flat, axis=0)  # (n, K, K - 1, F)
    gathered[..., 0:2] -= pos[:, :, None, :]  # p_i - p_k
    out[..., c:] = gathered.reshape(n, K, -1)
    return out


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
    R, pos, phi, holds, jam_pos, jam_vel = _selected(engine, index)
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
        out[..., c : c + 2] = jam_pos[:, None, :] - pos
        out[..., c + 2 : c + 4] = jam_vel[:, None, :]
        c += 4
    if cfg.directional:
        antennas = out[..., c:].reshape(n, K, K, 2)
        antennas[..., 0] = np.cos(phi)[:, drones]
        antennas[..., 1] = np.sin(phi)[:, drones]
    return out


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


# ---------------------------------------------------------------------- the set observation
def set_own_names(config: RelayConfig) -> list[str]:
    """Names of drone k's own features in the set observation (module docstring)."""
    names = ["sender.dx", "sender.dy", "receiver.dx", "receiver.dy"]
    if config.jammer:
        names += ["jammer.dx", "jammer.dy", "jammer.vx", "jammer.vy"]
    if config.directional:
        names += ["self.cos_phi", "self.sin_phi"]
    return names + ["self.has_message", "self.link_from_sender", "self.link_to_receiver"]


def set_entity_fields(config: RelayConfig) -> list[str]:
    """Field names of one entity (another drone) of the set observation (module docstring)."""
    fields = ["dx", "dy"] + (["cos_phi", "sin_phi"] if config.directional else [])
    return fields + ["has_message", "distance", "link_to_self", "link_from_self"]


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
    agent = _check_agent(config, agent)
    names = set_own_names(config)
    for i in set_others(config.n_agents)[agent]:
        names += [f"drone_{int(i)}.{f}" for f in set_entity_fields(config)]
    return names


def _links(engine: RelayEngine, index: np.ndarray | None) -> np.ndarray:
    """(m, K + 1, K + 1) bool link table (tx: sender, drones; rx: drones, receiver) from the
    engine's ``link_geometry`` and the link rule of :mod:`relay_gym.core.comms`."""
    cfg = engine.config
    gain, dist2, jam_dist2 = engine.link_geometry()
    ok = link_succeeds(gain, dist2, jam_dist2, cfg.c_jam, cfg.sinr_threshold)
    ok = np.broadcast_to(ok, dist2.shape)
    return ok if index is None else ok[index]


def set_observations(
    engine: RelayEngine, index: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(own, entities)`` float32 for the games at ``index`` (all if None): own (m, K, own_dim)
    and entities (m, K, K - 1, entity_dim), laid out as the module docstring's set table.
    Entity j of drone k is drone ``set_others(K)[k, j]`` (ascending index, k left out), so
    renumbering the other drones reorders drone k's entities and nothing else."""
    cfg = engine.config
    R, pos, phi, holds, jam_pos, jam_vel = _selected(engine, index)
    m, K = pos.shape[0], cfg.n_agents
    ok = _links(engine, index)  # (m, 1 + K, K + 1)
    own = np.empty((m, K, set_own_size(cfg)), dtype=np.float32)
    own[..., 0:2] = -pos
    own[..., 2] = R[:, None] - pos[..., 0]
    own[..., 3] = -pos[..., 1]
    c = 4
    if cfg.jammer:
        own[..., 4:6] = jam_pos[:, None, :] - pos
        own[..., 6:8] = jam_vel[:, None, :]
        c = 8
    if cfg.directional:
        cos_phi, sin_phi = np.cos(phi), np.sin(phi)
        own[..., c] = cos_phi
        own[..., c + 1] = sin_phi
        c += 2
    own[..., c] = holds
    own[..., c + 1] = ok[:, 0, :K]  # sender -> drone k
    own[..., c + 2] = ok[:, 1:, K]  # drone k -> receiver
    ents = np.empty((m, K, K - 1, set_entity_size(cfg)), dtype=np.float32)
    if K == 1:
        return own, ents
    others = set_others(K)  # (K, K - 1)
    me = np.arange(K)[:, None]
    delta = pos[:, others, :] - pos[:, :, None, :]  # (m, K, K - 1, 2): p_i - p_k
    ents[..., 0:2] = delta
    c = 2
    if cfg.directional:
        ents[..., 2] = cos_phi[:, others]
        ents[..., 3] = sin_phi[:, others]
        c = 4
    ents[..., c] = holds[:, others]
    ents[..., c + 1] = np.sqrt((delta * delta).sum(axis=-1))
    drone_links = ok[:, 1:, :K]  # (m, tx drone, rx drone)
    ents[..., c + 2] = drone_links[:, others, me]  # i -> k
    ents[..., c + 3] = drone_links[:, me, others]  # k -> i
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
    return 5 if config.directional else 3


def set_state_names(config: RelayConfig) -> tuple[list[str], list[str]]:
    """(globals names, per-drone field names) of the set state."""
    glob = ["R"] + (["jammer.x", "jammer.y", "jammer.dx", "jammer.dy"] if config.jammer else [])
    drone = ["x", "y"] + (["cos_phi", "sin_phi"] if config.directional else []) + ["has_message"]
    return glob, drone


def set_state(
    engine: RelayEngine, index: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(globals, drones)`` float32: the team-size-invariant global state (module docstring),
    (m, 1 [+ 4]) and (m, K, 3 [+ 2]); the same numbers as :func:`global_state`, with the drones
    as a set instead of K fixed slots."""
    cfg = engine.config
    state = global_state(engine, index)
    m, K = state.shape[0], cfg.n_agents
    per = set_state_drone_size(cfg)
    drones = state[:, 1 : 1 + K * per].reshape(m, K, per).copy()
    glob = np.concatenate([state[:, :1], state[:, 1 + K * per :]], axis=1)
    return glob, drones
