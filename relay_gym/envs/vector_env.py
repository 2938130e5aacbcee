"""A native Gymnasium vector env: ``num_envs`` centralized relay games in one batched engine.

Each game has its own random generator, seeded ``seed + i`` by ``reset(seed=seed)``: the rule of
every batched view (:mod:`relay_gym.envs.seeding`), as Gymnasium's SyncVectorEnv seeds its copies.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from relay_gym.core.actions import ActionDecoder, check_action_type, joint_action_space
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import InitialStates, initial_state_from_dict
from relay_gym.core.observations import global_state, global_state_size
from relay_gym.envs.env import check_reset_options
from relay_gym.envs.seeding import GameGenerators
from relay_gym.envs.view_config import config_from_kwargs

AUTORESET_MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}


class RelayVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`relay_gym.envs.env.RelayEnv` stepped as one batch.

    Args:
        num_envs: number of games (>= 1).
        autoreset_mode: ``"next_step"`` (Gymnasium's default: the step after an episode ends
            resets that game, ignoring its action, with reward 0) or ``"same_step"`` (the game is
            reset in the step that ends it; its last observation and info are in
            ``info["final_obs"]`` and ``info["final_info"]``).
        The other arguments are those of :class:`RelayEnv` (render_mode is not supported).

    Infos follow Gymnasium's vector convention: ``info["holders"]`` (num_envs, K),
    ``info["delivered"]`` (num_envs,), and at the steps where games end
    ``info["episode_metrics"]`` (a dict of arrays) with the mask ``info["_episode_metrics"]``.
    ``reset(options=...)`` takes ``"state"`` (one explicit state for every reset game, or a list of
    one per game) and ``"reset_mask"`` (reset only these games).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        config: RelayConfig | None = None,
        action_type: str = "continuous",
        autoreset_mode: str | AutoresetMode = "next_step",
        render_mode: str | None = None,
        **game_params: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError(f"RelayVectorEnv.render_mode: got {render_mode!r}; allowed: None")
        self.config = config_from_kwargs(config, game_params, "RelayVectorEnv")
        self.action_type = check_action_type(action_type)
        if isinstance(autoreset_mode, AutoresetMode):
            mode = autoreset_mode
        elif autoreset_mode in AUTORESET_MODES:
            mode = AUTORESET_MODES[autoreset_mode]
        else:
            raise ValueError(
                f"autoreset_mode: got {autoreset_mode!r}; allowed: {list(AUTORESET_MODES)}"
            )
        if mode not in AUTORESET_MODES.values():
            raise ValueError(
                f"autoreset_mode: {mode} is not supported; allowed: {list(AUTORESET_MODES)}"
            )
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.engine = RelayEngine(self.config, num_envs)
        self.num_envs = self.engine.n_envs
        self.max_steps = self.config.max_steps
        self.render_mode = None
        self._decoder = ActionDecoder(self.config, self.action_type, name="actions")
        size = global_state_size(self.config)
        self.single_observation_space = spaces.Box(-np.inf, np.inf, (size,), dtype=np.float32)
        self.single_action_space = joint_action_space(self.config, self.action_type)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._games = GameGenerators(self.num_envs)
        self._needs_reset = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    # ------------------------------------------------------------------ seeding and reset
    def _seed(self, seed: int | Sequence[int | None] | None) -> None:
        if seed is None:
            return
        self._games.seed(seed)
        first = seed if isinstance(seed, (int, np.integer)) else list(seed)[0]
        self._np_random, self._np_random_seed = seeding.np_random(first)

    def _sample(self, index: np.ndarray) -> InitialStates:
        """One fresh initial state for each game in ``index``, from that game's own generator."""
        return self._games.draw(self.config, index)

    def _explicit(self, state: Any, index: np.ndarray) -> InitialStates:
        if isinstance(state, dict):
            one = initial_state_from_dict(self.config, state)
            return InitialStates.concatenate([one] * len(index))
        if not isinstance(state, (list, tuple)) or len(state) != len(index):
            raise ValueError(
                f"reset options['state']: got {type(state).__name__}; expected a dict or a list of "
                f"{len(index)} dicts (one per reset game)"
            )
        return InitialStates.concatenate([initial_state_from_dict(self.config, s) for s in state])

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        options = check_reset_options(options)
        mask = options.get("reset_mask")
        if mask is None:
            index = np.arange(self.num_envs)
        else:
            mask = np.asarray(mask)
            if mask.dtype != bool or mask.shape != (self.num_envs,):
                raise ValueError(
                    f"reset options['reset_mask']: got {mask.dtype} {mask.shape}; "
                    f"expected a bool array of shape ({self.num_envs},)"
                )
            index = np.flatnonzero(mask)
        if options.get("state") is not None:
            states = self._explicit(options["state"], index)  # validated before any change
            self._seed(seed)
        else:
            self._seed(seed)
            states = self._sample(index)
        self.engine.reset(states, index)
        self._needs_reset[index] = False
        self._started = True
        return global_state(self.engine), self._step_info()

    # ------------------------------------------------------------------ step
    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("RelayVectorEnv.step: call reset() before step()")
        dp, dphi = self._decoder.decode(actions, self.num_envs)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            return self._step_next_step(dp, dphi)
        return self._step_same_step(dp, dphi)

    def _step_next_step(self, dp: np.ndarray, dphi: np.ndarray | None):
        restart = np.flatnonzero(self._needs_reset)
        result = self.engine.step(dp, dphi, rng=self._np_random)  # restarting games are inactive
        ended = result.terminated | result.truncated
        info = self._step_info()
        if ended.any():
            self._add_metrics(info, ended)
        if restart.size:
            self.engine.reset(self._sample(restart), restart)
        self._needs_reset = ended
        reward = result.reward.copy()
        reward[restart] = 0.0
        return global_state(self.engine), reward, result.terminated, result.truncated, info

    def _step_same_step(self, dp: np.ndarray, dphi: np.ndarray | None):
        result = self.engine.step(dp, dphi, rng=self._np_random)
        ended = result.terminated | result.truncated
        info = self._step_info()
        obs = global_state(self.engine)
        if ended.any():
            final_info = self._step_info()
            self._add_metrics(final_info, ended)
            self._add_metrics(info, ended)
            info["final_obs"] = np.where(ended[:, None], obs, np.nan).astype(np.float32)
            info["_final_obs"] = ended.copy()
            info["final_info"] = final_info
            info["_final_info"] = ended.copy()
            restart = np.flatnonzero(ended)
            self.engine.reset(self._sample(restart), restart)
            obs = global_state(self.engine)
        return obs, result.reward, result.terminated, result.truncated, info

    # ------------------------------------------------------------------ infos
    def _step_info(self) -> dict[str, Any]:
        n = self.num_envs
        every = np.ones(n, dtype=bool)
        return {
            "holders": self.engine.holds.copy(),
            "_holders": every,
            "delivered": self.engine.w >= 1,
            "_delivered": every.copy(),
        }

    def _add_metrics(self, info: dict[str, Any], ended: np.ndarray) -> None:
        metrics = self.engine.episode_metrics()
        info["episode_metrics"] = {key: value for key, value in metrics.items()}
        info["episode_metrics"].update({f"_{key}": ended.copy() for key in metrics})
        info["_episode_metrics"] = ended.copy()
