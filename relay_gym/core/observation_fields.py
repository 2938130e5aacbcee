"""The pieces every observation view shares (SPEC.md, "Observations"; layouts in
:mod:`relay_gym.core.observations`): the engine state of the selected games, the drone-index
check, and the field blocks that recur across the views.

A *drone block* is x-or-dx, y-or-dy, [cos phi, sin phi if directional], b: the global state's
per-drone slot, the set state's drone entity, and the head of the local view's "other drone"
block and of the set view's entity. The *own features* dp_s, dp_r, [dp_jam, v_jam if jammer],
[cos phi_k, sin phi_k if directional], b_k open both the local and the set view. Lengths are in
R_com and dp_x = p_x - p_k.
"""

from __future__ import annotations

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine

#: The jammer's entries of the global and set states: its position and its step displacement.
JAMMER_STATE_NAMES = ("jammer.x", "jammer.y", "jammer.dx", "jammer.dy")
#: The jammer's entries of a drone's observation: dp_jam = p_jam - p_k, then v_jam.
JAMMER_OFFSET_NAMES = ("jammer.dx", "jammer.dy", "jammer.vx", "jammer.vy")


def selected_state(engine: RelayEngine, index: np.ndarray | None) -> tuple[np.ndarray, ...]:
    """(R, pos, phi, holds, jam_pos, jam_vel) of the games at integer ``index`` (all if None)."""
    arrays = (engine.R, engine.pos, engine.phi, engine.holds, engine.jam_pos, engine.jam_vel)
    if index is None:
        return arrays
    return tuple(a[index] for a in arrays)


def check_agent(config: RelayConfig, agent: object) -> int:
    """``agent`` as an int if it is a drone index 0..K-1; else a ValueError."""
    K = config.n_agents
    if isinstance(agent, bool) or not isinstance(agent, (int, np.integer)) or not 0 <= agent < K:
        raise ValueError(f"agent: got {agent!r}; allowed: an integer in 0..{K - 1}")
    return int(agent)


def drone_fields(config: RelayConfig, position: tuple[str, str]) -> list[str]:
    """Field names of a drone block: the two ``position`` names (("x", "y") absolute, ("dx",
    "dy") relative), [cos_phi, sin_phi], has_message."""
    antennas = ["cos_phi", "sin_phi"] if config.directional else []
    return [*position, *antennas, "has_message"]


def drone_block_size(config: RelayConfig) -> int:
    """Length of a drone block: 3, or 5 when directional."""
    return 5 if config.directional else 3


def fill_drone_blocks(
    out: np.ndarray, config: RelayConfig, xy: np.ndarray, phi: np.ndarray, holds: np.ndarray
) -> None:
    """Write drone blocks into ``out[..., :drone_block_size]``: ``xy`` (..., 2) (positions or
    offsets), cos and sin of ``phi`` (...) when directional, then the flags ``holds`` (...)."""
    out[..., 0:2] = xy
    if config.directional:
        out[..., 2] = np.cos(phi)
        out[..., 3] = np.sin(phi)
    out[..., drone_block_size(config) - 1] = holds


def own_feature_names(config: RelayConfig) -> list[str]:
    """Names of the own features that open the local and the set view (module docstring)."""
    names = ["sender.dx", "sender.dy", "receiver.dx", "receiver.dy"]
    if config.jammer:
        names += JAMMER_OFFSET_NAMES
    if config.directional:
        names += ["self.cos_phi", "self.sin_phi"]
    return names + ["self.has_message"]


def own_feature_size(config: RelayConfig) -> int:
    """Length of the own features: 5 + 4 with the jammer + 2 when directional."""
    return 5 + (4 if config.jammer else 0) + (2 if config.directional else 0)


def fill_jammer_offsets(
    out: np.ndarray, column: int, pos: np.ndarray, jam_pos: np.ndarray, jam_vel: np.ndarray
) -> int:
    """Write every drone's dp_jam = p_jam - p_k and v_jam into ``out[..., column:column + 4]``
    (``out`` (n, K, D), ``pos`` (n, K, 2), ``jam_pos`` and ``jam_vel`` (n, 2)); the next column."""
    out[..., column : column + 2] = jam_pos[:, None, :] - pos
    out[..., column + 2 : column + 4] = jam_vel[:, None, :]
    return column + 4


def fill_own_features(out: np.ndarray, config: RelayConfig, state: tuple[np.ndarray, ...]) -> int:
    """Write every drone's own features into ``out`` (n, K, D) from ``state`` (the tuple of
    :func:`selected_state`), from column 0; returns the next column (own_feature_size)."""
    R, pos, phi, holds, jam_pos, jam_vel = state
    out[..., 0:2] = -pos  # p_s = (0, 0)
    out[..., 2] = R[:, None] - pos[..., 0]  # p_r = (R, 0)
    out[..., 3] = -pos[..., 1]
    c = 4
    if config.jammer:
        c = fill_jammer_offsets(out, c, pos, jam_pos, jam_vel)
    if config.directional:
        out[..., c] = np.cos(phi)
        out[..., c + 1] = np.sin(phi)
        c += 2
    out[..., c] = holds
    return c + 1
