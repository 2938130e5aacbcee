"""Initial states of the relay game (SPEC.md, "Initial states"), batched.

A batch of n initial states is an :class:`InitialStates`; every array has the batch first:
``R (n,)``, ``agent_pos (n, K, 2)``, ``agent_phi (n, K)``, ``jammer_pos (n, 2)``,
``jammer_vel (n, 2)``. Lengths in R_com, angles in radians.

Sampling draws, in this order and always all of them (so the same seed gives the same drones
and bases in every scenario, and a jammer that is simply ignored when it is off):
R (n), agent radius u (n, K), agent angle (n, K), agent phi (n, K), jammer region choice (n),
jammer point (n, 2 uniforms), jammer heading offset (n).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from relay_gym.core.config import RelayConfig

#: Half-width of the jammer area C around the segment [p_s, p_r], in R_com.
JAMMER_AREA_RADIUS = 1.5
#: Radius rho of the drones' start disc B(p_c, rho) in units of R (SPEC.md: rho = 0.6 R).
START_DISC_RADIUS = 0.6


@dataclass(frozen=True)
class InitialStates:
    """A batch of initial states (arrays as documented in the module docstring)."""

    R: np.ndarray  # (n,)
    agent_pos: np.ndarray  # (n, K, 2)
    agent_phi: np.ndarray  # (n, K)
    jammer_pos: np.ndarray  # (n, 2)
    jammer_vel: np.ndarray  # (n, 2)

    def __len__(self) -> int:
        return int(self.R.shape[0])

    @property
    def n_agents(self) -> int:
        return int(self.agent_pos.shape[1])

    def subset(self, index: Any) -> InitialStates:
        """The states at ``index`` (an int, slice, mask or index array), still batched."""
        idx = np.arange(len(self))[index]
        idx = np.atleast_1d(idx)
        return InitialStates(
            R=self.R[idx],
            agent_pos=self.agent_pos[idx],
            agent_phi=self.agent_phi[idx],
            jammer_pos=self.jammer_pos[idx],
            jammer_vel=self.jammer_vel[idx],
        )

    def as_dict(self, i: int) -> dict[str, Any]:
        """State ``i`` in the explicit-state format of ``reset(options={"state": ...})``."""
        return {
            "R": float(self.R[i]),
            "agent_pos": self.agent_pos[i].copy(),
            "agent_phi": self.agent_phi[i].copy(),
            "jammer_pos": self.jammer_pos[i].copy(),
            "jammer_vel": self.jammer_vel[i].copy(),
        }

    @staticmethod
    def concatenate(parts: list[InitialStates]) -> InitialStates:
        """One batch from several."""
        return InitialStates(
            R=np.concatenate([p.R for p in parts]),
            agent_pos=np.concatenate([p.agent_pos for p in parts]),
            agent_phi=np.concatenate([p.agent_phi for p in parts]),
            jammer_pos=np.concatenate([p.jammer_pos for p in parts]),
            jammer_vel=np.concatenate([p.jammer_vel for p in parts]),
        )


def distance_to_segment(points: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Distance of points (n, ..., 2) to the segment [(0, 0), (R, 0)], R shaped (n,)."""
    R = np.asarray(R, dtype=np.float64).reshape((-1,) + (1,) * (points.ndim - 2))
    x = np.clip(points[..., 0], 0.0, R)
    return np.hypot(points[..., 0] - x, points[..., 1])


def sample_initial_states(config: RelayConfig, n: int, rng: np.random.Generator) -> InitialStates:
    """n initial states drawn from SPEC.md's distribution with the generator ``rng``."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"sample_initial_states: n must be an integer >= 0, got {n!r}")
    K, rc = config.n_agents, config.r_com
    R = rng.uniform(K * rc, (K + 4) * rc, size=n)
    agent_pos = sample_start_disc(R[:, None], (n, K), rng)
    agent_phi = rng.uniform(0.0, 2 * np.pi, size=(n, K))
    jammer_pos = _sample_jammer_area(R, JAMMER_AREA_RADIUS * rc, rng)
    heading_offset = rng.uniform(-0.5 * np.pi, 0.5 * np.pi, size=n)
    to_centre = np.stack([0.5 * R - jammer_pos[:, 0], -jammer_pos[:, 1]], axis=-1)
    heading = np.arctan2(to_centre[:, 1], to_centre[:, 0]) + heading_offset
    jammer_vel = config.sigma_j * np.stack([np.cos(heading), np.sin(heading)], axis=-1)
    return InitialStates(R, agent_pos, agent_phi, jammer_pos, jammer_vel)


def sample_start_disc(R: np.ndarray, size: Any, rng: np.random.Generator) -> np.ndarray:
    """Points (*size, 2) drawn from the start disc B(p_c, 0.6 R), p_c = (R / 2, 0): radius
    0.6 R sqrt(u), then a uniform angle (SPEC.md's law); ``R`` broadcasts against ``size``."""
    radius = START_DISC_RADIUS * R * np.sqrt(rng.uniform(size=size))
    angle = rng.uniform(0.0, 2 * np.pi, size=size)
    return np.stack([0.5 * R + radius * np.cos(angle), radius * np.sin(angle)], axis=-1)


def _sample_jammer_area(R: np.ndarray, half_width: float, rng: np.random.Generator) -> np.ndarray:
    """Uniform points on the capsule of half-width ``half_width`` around [(0,0), (R,0)].

    The capsule is a rectangle R x 2w plus a disc of radius w split into its left half (at the
    sender) and right half (at the receiver); a region is picked in proportion to its area.
    """
    n = R.shape[0]
    w = half_width
    rect_area = 2 * w * R
    p_rect = rect_area / (rect_area + np.pi * w * w)
    in_rect = rng.uniform(size=n) < p_rect
    u = rng.uniform(size=(n, 2))
    rect = np.stack([u[:, 0] * R, (2 * u[:, 1] - 1) * w], axis=-1)
    rad, ang = w * np.sqrt(u[:, 0]), 2 * np.pi * u[:, 1]
    disc = np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=-1)
    disc[:, 0] += np.where(disc[:, 0] >= 0.0, R, 0.0)
    return np.where(in_rect[:, None], rect, disc)


def dimensioning_states(config: RelayConfig, R: np.ndarray | float) -> InitialStates:
    """The dimensioning state x#: every drone at (1.1 R, 0), phi = 0, for each R given.

    The jammer is parked far away with zero velocity (x# is used in the jammer-free game)."""
    R = np.atleast_1d(np.asarray(R, dtype=np.float64))
    n, K = R.shape[0], config.n_agents
    agent_pos = np.zeros((n, K, 2))
    agent_pos[..., 0] = 1.1 * R[:, None]
    far = np.stack([0.5 * R, np.full(n, 1e6)], axis=-1)
    return InitialStates(R, agent_pos, np.zeros((n, K)), far, np.zeros((n, 2)))


#: Relative slack of the checks of explicit states (a point exactly on the edge of C, a jammer
#: speed exactly sigma_j, computed in floating point, are accepted).
_EDGE_TOLERANCE = 1e-9


def check_initial_states(
    config: RelayConfig,
    states: InitialStates,
    where: str = "state",
    rows: Sequence[str] | None = None,
) -> None:
    """``ValueError`` naming the field and the row unless every state is one SPEC.md allows.

    Checked: K drones, finite numbers, R > 0 and, when ``config.jammer`` is on, a jammer in its
    area C (within 1.5 R_com of the segment [p_s, p_r], SPEC.md "Scene") moving at most sigma_j
    per step (SPEC.md draws exactly sigma_j; a still jammer is allowed for hand-made states).
    Without the jammer its fields play no part and are not checked. ``rows`` names the states
    in messages (e.g. "idx 17"); by default "row i", or nothing for a single state.
    """
    n = len(states)

    def name(j: int) -> str:
        if rows is not None:
            return f"{where}, {rows[j]}"
        return where if n == 1 else f"{where}, row {j}"

    K = config.n_agents
    if states.n_agents != K:
        raise ValueError(
            f"{where}: agent_pos holds {states.n_agents} drones per state; the game has K={K}"
        )
    fields = [("R", states.R), ("agent_pos", states.agent_pos), ("agent_phi", states.agent_phi)]
    if config.jammer:
        fields += [("jammer_pos", states.jammer_pos), ("jammer_vel", states.jammer_vel)]
    for field, values in fields:
        finite = np.isfinite(values).reshape(n, -1).all(axis=1)
        if not finite.all():
            j = int(np.flatnonzero(~finite)[0])
            raise ValueError(f"{name(j)}: {field} {np.asarray(values[j]).tolist()} is not finite")
    bad_r = np.flatnonzero(~(states.R > 0))
    if bad_r.shape[0]:
        j = int(bad_r[0])
        raise ValueError(f"{name(j)}: R {float(states.R[j])!r} must be > 0")
    if not config.jammer:
        return
    half_width = JAMMER_AREA_RADIUS * config.r_com
    gap = distance_to_segment(states.jammer_pos[:, None, :], states.R)[:, 0]  # (n,)
    outside = np.flatnonzero(gap > half_width * (1 + _EDGE_TOLERANCE))
    if outside.shape[0]:
        j = int(outside[0])
        raise ValueError(
            f"{name(j)}: jammer_pos {states.jammer_pos[j].tolist()} is {gap[j]:.4g} R_com from "
            f"the segment between the bases (R = {float(states.R[j]):g}); the jammer must start "
            f"in its area C, within {half_width:g} R_com of it (SPEC.md, Scene)"
        )
    speed = np.hypot(states.jammer_vel[:, 0], states.jammer_vel[:, 1])  # (n,)
    fast = np.flatnonzero(speed > config.sigma_j * (1 + _EDGE_TOLERANCE))
    if fast.shape[0]:
        j = int(fast[0])
        raise ValueError(
            f"{name(j)}: jammer_vel {states.jammer_vel[j].tolist()} has length {speed[j]:.4g}; "
            f"the jammer moves at most sigma_j = {config.sigma_j:g} per step (SPEC.md)"
        )


def _as_float_array(state: Mapping[str, Any], key: str, shape: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.asarray(state[key], dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"state[{key!r}]: not numeric ({exc}); expected shape {shape}") from None
    if arr.shape != shape:
        raise ValueError(f"state[{key!r}]: got shape {arr.shape}; expected shape {shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"state[{key!r}]: got non-finite values {arr.tolist()}; must be finite")
    return arr


def initial_state_from_dict(config: RelayConfig, state: Mapping[str, Any]) -> InitialStates:
    """One explicit initial state as a batch of one, validated against ``config``.

    Keys: ``R`` (> 0), ``agent_pos`` (K, 2), ``agent_phi`` (K,; optional when not directional,
    default 0), and ``jammer_pos`` (2,), ``jammer_vel`` (2,) when the jammer is on (optional,
    and then both or neither, without it). Raises ``ValueError`` naming the key for a missing
    key, a wrong shape, a non-finite value or a state outside SPEC.md
    (:func:`check_initial_states`: a jammer outside its area C or faster than sigma_j).
    """
    if not isinstance(state, Mapping):
        raise ValueError(f"state: got {type(state).__name__}; expected a dict of arrays")
    K = config.n_agents
    required = ["R", "agent_pos"]
    if config.directional:
        required.append("agent_phi")
    if config.jammer:
        required += ["jammer_pos", "jammer_vel"]
    missing = [k for k in required if k not in state]
    if missing:
        raise ValueError(f"state: missing keys {missing}; required keys are {required}")
    known = {"R", "agent_pos", "agent_phi", "jammer_pos", "jammer_vel"}
    unknown = sorted(set(state) - known)
    if unknown:
        raise ValueError(f"state: unknown keys {unknown}; allowed keys are {sorted(known)}")
    R = _as_float_array(state, "R", ())
    if R <= 0:
        raise ValueError(f"state['R']: got {float(R)}; must be > 0")
    pos = _as_float_array(state, "agent_pos", (K, 2))
    phi = _as_float_array(state, "agent_phi", (K,)) if "agent_phi" in state else np.zeros(K)
    if ("jammer_pos" in state) != ("jammer_vel" in state):
        given, other = ("jammer_pos", "jammer_vel")[:: 1 if "jammer_pos" in state else -1]
        raise ValueError(f"state: {given!r} given without {other!r}; give both or neither")
    if "jammer_pos" in state:
        jam_pos = _as_float_array(state, "jammer_pos", (2,))
        jam_vel = _as_float_array(state, "jammer_vel", (2,))
    else:
        jam_pos, jam_vel = np.array([0.5 * float(R), 1e6]), np.zeros(2)
    states = InitialStates(
        R=R.reshape(1),
        agent_pos=pos[None],
        agent_phi=np.mod(phi, 2 * np.pi)[None],
        jammer_pos=jam_pos[None],
        jammer_vel=jam_vel[None],
    )
    check_initial_states(config, states)
    return states
