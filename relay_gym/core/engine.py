"""The batched relay-game engine: one step function for n games of K drones (SPEC.md, "One step").

Every view of the game (the Gymnasium env, the vector env, the PettingZoo view, the SB3 slot
VecEnv, the baseline and the evaluation harness) drives this class; none of them repeats a rule.

State arrays (float64 unless noted; lengths in R_com, angles in radians)::

    R          (n,)        base distance; sender at (0, 0), receiver at (R, 0)
    budget     (n,)        budget(R; K)
    pos        (n, K, 2)   drone positions p_k
    phi        (n, K)      antenna orientations phi_k in [0, 2 pi)
    holds      (n, K)      bool, message flags b_k
    w          (n,)        int8, end-of-game variable (0 before, 1 at, 2 after delivery)
    jam_pos    (n, 2)      jammer position p_j
    jam_vel    (n, 2)      jammer displacement per step dp_j
    t          (n,)        int64, steps played in the current episode

Episode bookkeeping: ``disc_cost`` (sum_t gamma^t cost_t), ``discount`` (gamma^t),
``path_length`` (D_tot so far) and ``t_del`` (T, or -1 before delivery).

A game is *active* while w = 0 and t < T_max. Stepping a game that is not active changes
nothing and gives reward 0 (the absorbing end; a delivered game's w still goes 1 -> 2).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from relay_gym.core.budget import budget_values
from relay_gym.core.comms import array_gain, link_succeeds, wrap_angle
from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import JAMMER_AREA_RADIUS, InitialStates

#: The per-episode metrics of SPEC.md, in the order every table and CSV of the project uses.
METRIC_NAMES: tuple[str, ...] = ("success", "T_del", "D_tot", "V", "budget")
#: Python type of each metric when a single episode's value is reported (infos, records).
METRIC_TYPES: dict[str, type] = {
    "success": bool, "T_del": int, "D_tot": float, "V": float, "budget": float,
}  # fmt: skip

_STATE_FIELDS = (
    "R", "budget", "pos", "phi", "holds", "w", "jam_pos", "jam_vel", "t",
    "disc_cost", "discount", "path_length", "t_del",
)  # fmt: skip


@dataclass(frozen=True)
class StepResult:
    """What one batched step returns; every array is shaped (n,)."""

    reward: np.ndarray  # r_t = -cost_t + gamma * budget * [w_{t+1} = 1]
    cost: np.ndarray  # cost_t (clipped actions)
    terminated: np.ndarray  # bool: delivered at this step
    truncated: np.ndarray  # bool: reached T_max at this step without delivery
    drone_reward: np.ndarray | None = None
    """(n, K) per-drone training rewards where a training layer pays each drone its own (the
    exchange bonus with ``credit="drone"``, ``relay_gym.training.aids``); None: every drone's
    reward is ``reward``. The engine itself never sets it."""

    def rewards_per_drone(self, n_agents: int) -> np.ndarray:
        """(n, K): ``drone_reward`` if set, else the team ``reward`` for every drone."""
        if self.drone_reward is not None:
            return self.drone_reward
        return np.repeat(self.reward[:, None], n_agents, axis=1)


class RelayEngine:
    """n games of the relay game of ``config``, stepped together.

    Args:
        config: the game's parameters.
        n_envs: number of games in the batch (>= 1).
    """

    def __init__(self, config: RelayConfig, n_envs: int) -> None:
        if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
            raise ValueError(f"RelayEngine.n_envs: got {n_envs!r}; allowed: an integer >= 1")
        self.config = config
        self.n_envs = int(n_envs)
        self.n_agents = config.n_agents
        self.max_steps = config.max_steps
        n, K = self.n_envs, self.n_agents
        self.R = np.ones(n)
        self.budget = np.zeros(n)
        self.pos = np.zeros((n, K, 2))
        self.phi = np.zeros((n, K))
        self.holds = np.zeros((n, K), dtype=bool)
        self.w = np.zeros(n, dtype=np.int8)
        self.jam_pos = np.zeros((n, 2))
        self.jam_vel = np.zeros((n, 2))
        self.t = np.zeros(n, dtype=np.int64)
        self.disc_cost = np.zeros(n)
        self.discount = np.ones(n)
        self.path_length = np.zeros(n)
        self.t_del = np.full(n, -1, dtype=np.int64)
        self.w[:] = 2  # no game is active before its first reset
        # link buffers, reused every step: constant rows are set once
        self._tx = np.zeros((n, K + 1, 2))  # sender, then drones
        self._rx = np.zeros((n, K + 1, 2))  # drones, then receiver (R, 0)
        self._sending = np.ones((n, K + 1, 1), dtype=bool)  # the sender always sends
        self._gain = np.ones((n, K + 1, K + 1)) if config.directional else 1.0

    # ------------------------------------------------------------------ reset
    def reset(self, states: InitialStates, index: Any = None) -> None:
        """Start new episodes from ``states`` in the games at ``index`` (all games if None).

        ``index`` is a bool mask (n,) or integer indices; ``states`` holds one state per selected
        game, in order. This is the one reset path: autoreset of some games goes through it too.
        """
        idx = self._indices(index)
        if len(states) != idx.shape[0]:
            raise ValueError(
                f"RelayEngine.reset: got {len(states)} states for {idx.shape[0]} games"
            )
        if states.n_agents != self.n_agents:
            raise ValueError(
                f"RelayEngine.reset: states have K={states.n_agents}; "
                f"the engine has K={self.n_agents}"
            )
        if idx.shape[0] == 0:
            return
        self.R[idx] = states.R
        self._rx[idx, self.n_agents, 0] = states.R  # the receiver base
        self.budget[idx] = budget_values(self.config, states.R)
        self.pos[idx] = states.agent_pos
        self.phi[idx] = np.mod(states.agent_phi, 2 * np.pi)
        self.holds[idx] = False
        self.w[idx] = 0
        self.jam_pos[idx] = states.jammer_pos
        self.jam_vel[idx] = states.jammer_vel
        self.t[idx] = 0
        self.disc_cost[idx] = 0.0
        self.discount[idx] = 1.0
        self.path_length[idx] = 0.0
        self.t_del[idx] = -1

    def _indices(self, index: Any) -> np.ndarray:
        if index is None:
            return np.arange(self.n_envs)
        index = np.asarray(index)
        if index.dtype == bool:
            if index.shape != (self.n_envs,):
                raise ValueError(f"RelayEngine: mask shape {index.shape} != ({self.n_envs},)")
            return np.flatnonzero(index)
        return np.atleast_1d(index).astype(np.int64)

    # ------------------------------------------------------------------ step
    @property
    def active(self) -> np.ndarray:
        """(n,) bool: games still being played (w = 0 and t < T_max)."""
        return (self.w == 0) & (self.t < self.max_steps)

    @property
    def done(self) -> np.ndarray:
        """(n,) bool: games whose episode has ended (delivered or truncated)."""
        return ~self.active

    def step(
        self,
        dp: np.ndarray,
        dphi: np.ndarray | None = None,
        rng: np.random.Generator | Sequence[np.random.Generator] | None = None,
    ) -> StepResult:
        """Advance every game by one step.

        Args:
            dp: (n, K, 2) requested displacements in R_com; scaled onto the ball of radius
                sigma_p when longer.
            dphi: (n, K) requested antenna turns in radians, clipped to [-sigma_phi, sigma_phi];
                ignored (taken as 0) in isotropic scenarios. None means no turn.
            rng: generator for the optional transition noise (needed only when it is on): one
                for the whole batch, or a sequence of ``n`` (game g draws its position noise
                (K, 2), then its antenna noise (K,), from ``rng[g]``, and only while active: the
                draws of a batch of one, so game g plays as a single env with that generator).

        Raises:
            ValueError: for a wrong shape or a non-finite value; the state is then unchanged.
        """
        cfg = self.config
        n, K = self.n_envs, self.n_agents
        dp = np.asarray(dp, dtype=np.float64)
        if dp.shape != (n, K, 2):
            raise ValueError(f"RelayEngine.step: dp has shape {dp.shape}; expected {(n, K, 2)}")
        if not np.isfinite(dp).all():
            raise ValueError("RelayEngine.step: dp contains NaN or infinite values; must be finite")
        if cfg.directional and dphi is not None:
            dphi = np.asarray(dphi, dtype=np.float64)
            if dphi.shape != (n, K):
                raise ValueError(
                    f"RelayEngine.step: dphi has shape {dphi.shape}; expected {(n, K)}"
                )
            if not np.isfinite(dphi).all():
                raise ValueError("RelayEngine.step: dphi contains NaN or infinite values")
        else:
            dphi = None

        active = (self.w == 0) & (self.t < self.max_steps)
        all_active = bool(active.all())
        delivered_before = self.w == 1
        # 1. clip onto the ball of radius sigma_p (inactive games do not move)
        with np.errstate(over="ignore"):
            norm2 = (dp * dp).sum(axis=2)  # (n, K); inf where |dp| > ~1e154
        s2 = cfg.sigma_p * cfg.sigma_p
        if norm2.max() > s2:
            too_long = norm2 > s2
            requested = dp
            dp = (
                dp
                * np.where(too_long, cfg.sigma_p / np.sqrt(np.maximum(norm2, s2)), 1.0)[..., None]
            )
            huge = np.isinf(norm2)  # |dp|^2 overflowed: scale by the largest component first
            if huge.any():
                unit = requested[huge] / np.abs(requested[huge]).max(axis=-1, keepdims=True)
                dp[huge] = unit * (cfg.sigma_p / np.sqrt((unit * unit).sum(axis=-1)))[:, None]
            norm2 = np.minimum(norm2, s2)
        if not all_active:
            dp = dp * active[:, None, None]
            norm2 = norm2 * active[:, None]
        # 2. move
        self.pos += dp
        if dphi is not None:
            dphi = np.minimum(np.maximum(dphi, -cfg.sigma_phi), cfg.sigma_phi)
            if not all_active:
                dphi = dphi * active[:, None]
            self.phi = np.mod(self.phi + dphi, 2 * np.pi)
        if cfg.noise_pos > 0 or cfg.noise_phi > 0:
            self._add_noise(active, rng)
        # 3. jammer: reflect its displacement when it is outside C, then move
        if cfg.jammer:
            jx, jy = self.jam_pos[:, 0], self.jam_pos[:, 1]
            gap_x = jx - np.minimum(np.maximum(jx, 0.0), self.R)
            outside = gap_x * gap_x + jy * jy > (JAMMER_AREA_RADIUS * cfg.r_com) ** 2
            if not all_active:
                outside &= active
            self.jam_vel[outside] *= -1.0
            if all_active:
                self.jam_pos += self.jam_vel
            else:
                self.jam_pos += self.jam_vel * active[:, None]
        # 4. messages, with the holders from before this step
        heard = self._heard_by(self.holds)  # (n, K + 1): drones, then the receiver
        if not all_active:
            heard &= active[:, None]
        self.holds |= heard[:, :K]
        delivered_now = heard[:, K]
        any_delivered = bool(delivered_now.any())
        # reward and bookkeeping
        cost = cfg.c_pos * norm2.sum(axis=1)
        if dphi is not None:
            cost += cfg.c_phi * (dphi * dphi).sum(axis=1)
        reward = -cost
        if any_delivered:
            reward += cfg.gamma * self.budget * delivered_now
        self.disc_cost += self.discount * cost
        self.path_length += np.sqrt(norm2).sum(axis=1)
        if all_active:
            self.discount *= cfg.gamma
        else:
            self.discount[active] *= cfg.gamma
        self.t += active
        if any_delivered:
            self.t_del[delivered_now] = self.t[delivered_now]
            self.w[delivered_now] = 1
        if delivered_before.any():
            self.w[delivered_before] = 2
        truncated = active & ~delivered_now & (self.t >= self.max_steps)
        return StepResult(reward=reward, cost=cost, terminated=delivered_now, truncated=truncated)

    def link_geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """``(gain, dist2, jam_dist2)`` of every link at the current positions, orientations and
        jammer (SPEC.md, "Communication"): transmitter axis = sender base (0), then drones 1..K;
        receiver axis = drones 0..K-1, then the receiver base (K). ``gain`` and ``dist2`` are
        (n, K + 1, K + 1), ``jam_dist2`` (n, 1, K + 1) or None without the jammer. The arrays are
        the engine's work buffers: read them before the next step."""
        cfg = self.config
        K = self.n_agents
        tx, rx = self._tx, self._rx
        tx[:, 1:] = self.pos
        rx[:, :K] = self.pos
        delta = rx[:, None, :, :] - tx[:, :, None, :]  # (n, tx, rx, 2)
        dx, dy = delta[..., 0], delta[..., 1]
        dist2 = dx * dx + dy * dy  # (n, tx, rx)
        gain = self._gain
        if cfg.directional:
            theta = np.arctan2(dy[:, 1:], dx[:, 1:]) - self.phi[:, :, None]
            gain[:, 1:, :] = array_gain(wrap_angle(theta), cfg.n_elements)
        jam_dist2 = None
        if cfg.jammer:
            dj = rx - self.jam_pos[:, None, :]
            jam_dist2 = (dj * dj).sum(axis=2)[:, None, :]  # (n, 1, rx)
        return gain, dist2, jam_dist2

    def link_success(self) -> np.ndarray:
        """(n, K + 1, K + 1) bool: the links that succeed (SPEC.md's link rule,
        :func:`relay_gym.core.comms.link_succeeds`) at the current positions, orientations and
        jammer; axes as :meth:`link_geometry`'s. A new array, not a work buffer."""
        cfg = self.config
        gain, dist2, jam_dist2 = self.link_geometry()
        ok = link_succeeds(gain, dist2, jam_dist2, cfg.c_jam, cfg.sinr_threshold)
        return np.broadcast_to(ok, dist2.shape)

    def _heard_by(self, holders: np.ndarray) -> np.ndarray:
        """(n, K + 1) bool: which drones (then the receiver base) a link from the sender or from
        a drone in ``holders`` (n, K) reaches, at the current positions and orientations."""
        ok = self.link_success()
        sending = self._sending
        sending[:, 1:, 0] = holders
        return (ok & sending).any(axis=1)

    def _add_noise(
        self,
        active: np.ndarray,
        rng: np.random.Generator | Sequence[np.random.Generator] | None,
    ) -> None:
        if rng is None:
            raise ValueError("RelayEngine.step: transition noise is on, so an rng is required")
        cfg = self.config
        if not isinstance(rng, np.random.Generator):
            if len(rng) != self.n_envs:
                raise ValueError(
                    f"RelayEngine.step: got {len(rng)} generators for {self.n_envs} games"
                )
            K = self.n_agents
            for g in np.flatnonzero(active).tolist():
                if cfg.noise_pos > 0:
                    self.pos[g] += rng[g].normal(0.0, cfg.noise_pos, (K, 2))
                if cfg.noise_phi > 0 and cfg.directional:
                    noise = rng[g].normal(0.0, cfg.noise_phi, K)
                    self.phi[g] = np.mod(self.phi[g] + noise, 2 * np.pi)
            return
        if cfg.noise_pos > 0:
            self.pos += rng.normal(0.0, cfg.noise_pos, self.pos.shape) * active[:, None, None]
        if cfg.noise_phi > 0 and cfg.directional:
            noise = rng.normal(0.0, cfg.noise_phi, self.phi.shape) * active[:, None]
            self.phi = np.mod(self.phi + noise, 2 * np.pi)

    # ------------------------------------------------------------------ metrics
    @property
    def value(self) -> np.ndarray:
        """(n,) V so far: gamma^T budget - sum_{t<T} gamma^t cost_t once delivered, else
        -sum gamma^t cost_t (the episode's V once it has ended)."""
        delivered = self.w >= 1
        return np.where(delivered, self.discount * self.budget, 0.0) - self.disc_cost

    def episode_metrics(self, index: Any = None) -> dict[str, np.ndarray]:
        """Per-episode metrics of the games at ``index``, keyed by :data:`METRIC_NAMES`: success,
        T_del (T_max when not delivered), D_tot, V and budget, each an array over the games."""
        idx = self._indices(index)
        success = self.w[idx] >= 1
        return {
            "success": success,
            "T_del": np.where(success, self.t_del[idx], self.max_steps),
            "D_tot": self.path_length[idx].copy(),
            "V": self.value[idx],
            "budget": self.budget[idx].copy(),
        }

    # ------------------------------------------------------------------ snapshots
    def snapshot(self) -> dict[str, np.ndarray]:
        """A copy of every state and bookkeeping array (for replay and takeover)."""
        return {name: getattr(self, name).copy() for name in _STATE_FIELDS}

    def restore(self, snapshot: dict[str, np.ndarray]) -> None:
        """Put back a state taken by :meth:`snapshot` (of an engine with the same n and K)."""
        for name in _STATE_FIELDS:
            value = snapshot[name]
            if value.shape != getattr(self, name).shape:
                raise ValueError(f"RelayEngine.restore: {name} has shape {value.shape}")
            setattr(self, name, value.copy())
        self._rx[:, self.n_agents, 0] = self.R
