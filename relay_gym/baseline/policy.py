"""``BaselinePolicy``: the paper's baseline controller as a
:class:`relay_gym.core.policy.BatchPolicy`.

Batched use (rollout, evaluation harness)::

    policy = BaselinePolicy(config)
    policy.reset_batch(engine, index)     # plans games ``index`` from their current state
    actions = policy.act_batch(engine)    # (n, K, action_dim) in [-1, 1]

Single-game use with the centralized Gymnasium env (obs = the global state)::

    policy.reset()
    action = policy.act(obs)              # (K, action_dim)

The single-game form keeps a one-game :class:`RelayEngine` mirror filled from ``obs`` (R,
positions, orientations, flags, jammer) and counts the steps itself since ``reset()``; it plans
on the first ``act`` after ``reset()``, so it can also take over an episode at any step.
"""

from __future__ import annotations

import numpy as np

from relay_gym.baseline.executor import PlanExecutor
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.observations import global_state_size


class BaselinePolicy:
    """The baseline controller (planner + executor), continuous actions.

    Args:
        config: the game's parameters (its K, scenario, sigma_p, sigma_phi and R_com are used).
    """

    action_type = "continuous"

    def __init__(self, config: RelayConfig) -> None:
        self.config = config
        self._executor: PlanExecutor | None = None
        self._mirror: RelayEngine | None = None
        self._mirror_exec: PlanExecutor | None = None
        self._steps = 0
        self._planned = False

    # ------------------------------------------------------------------ batched
    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        """Plan games ``index`` of ``engine`` from their current state."""
        if engine.n_agents != self.config.n_agents:
            raise ValueError(
                f"BaselinePolicy: engine has K={engine.n_agents}, policy K={self.config.n_agents}"
            )
        if self._executor is None or self._executor.engine is not engine:
            self._executor = PlanExecutor(engine)
        self._executor.plan(np.atleast_1d(np.asarray(index, dtype=np.int64)))

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        """(n, K, action_dim) actions in [-1, 1] for the current state of every game."""
        if self._executor is None or self._executor.engine is not engine:
            self.reset_batch(engine, np.arange(engine.n_envs))
        assert self._executor is not None
        dp, dphi = self._executor.actions()
        return self._encode(dp, dphi)

    def _encode(self, dp: np.ndarray, dphi: np.ndarray | None) -> np.ndarray:
        cfg = self.config
        out = np.empty(dp.shape[:2] + (cfg.action_dim,))
        out[..., :2] = dp / cfg.sigma_p
        if cfg.directional:
            out[..., 2] = (0.0 if dphi is None else dphi) / cfg.sigma_phi
        return np.clip(out, -1.0, 1.0)

    # ------------------------------------------------------------------ single game
    def reset(self) -> None:
        """Start a new episode of the single-game form (the next ``act`` plans)."""
        self._steps = 0
        self._planned = False

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(K, action_dim) action for the env's global state ``obs``."""
        cfg = self.config
        obs = np.asarray(obs, dtype=np.float64).reshape(-1)
        if obs.shape[0] != global_state_size(cfg):
            raise ValueError(
                f"BaselinePolicy.act: obs has {obs.shape[0]} entries; the global state of this "
                f"config has {global_state_size(cfg)}"
            )
        if self._mirror is None:
            self._mirror = RelayEngine(cfg, 1)
            self._mirror_exec = PlanExecutor(self._mirror)
        ex = self._mirror_exec
        assert ex is not None
        self._fill_mirror(obs)
        if not self._planned:
            ex.plan(np.array([0]))
            self._planned = True
        dp, dphi = ex.actions()
        self._steps += 1
        return self._encode(dp, dphi)[0]

    def _fill_mirror(self, obs: np.ndarray) -> None:
        cfg = self.config
        eng = self._mirror
        assert eng is not None
        K = cfg.n_agents
        per = 5 if cfg.directional else 3
        drones = obs[1 : 1 + K * per].reshape(K, per)
        eng.R[0] = obs[0]
        eng.pos[0] = drones[:, 0:2]
        if cfg.directional:
            eng.phi[0] = np.mod(np.arctan2(drones[:, 3], drones[:, 2]), 2 * np.pi)
        eng.holds[0] = drones[:, -1] > 0.5
        if cfg.jammer:
            eng.jam_pos[0] = obs[-4:-2]
            eng.jam_vel[0] = obs[-2:]
        eng.w[0] = 0
        eng.t[0] = self._steps
