"""A native Gymnasium vector env: ``num_envs`` centralized relay games in one batched engine.

Each game has its own random generator, seeded ``seed + i`` by ``reset(seed=seed)``: the rule of
every batched view (:mod:`relay_gym.envs.seeding`), as Gymnasium's SyncVectorEnv seeds its copies.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from relay_gym.core.actions import ActionDecoder, check_action_type, joint_action_space
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import METRIC_NAMES, METRIC_TYPES, RelayEngine
from relay_gym.core.initial_states import InitialStates, initial_state_from_dict
from relay_gym.core.observations import global_state, global_state_size
from relay_gym.envs.env import check_reset_options
from relay_gym.envs.render import RENDER_FPS, SceneRenderer, TraceRecorder, check_render_mode
from relay_gym.envs.seeding import GameGenerators, check_seed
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
        render_mode: None or ``"rgb_array"``: ``render()`` returns a tuple of one (H, W, 3)
            uint8 frame per game, each game's episode so far drawn as ``RelayEnv`` draws it (as
            ``SyncVectorEnv.render`` gives one frame per copy).
        The other arguments are those of :class:`RelayEnv`.

    Step for step this is ``gymnasium.vector.SyncVectorEnv`` over ``num_envs`` RelayEnv (the
    test ``tests/envs/test_vector_env_sync.py`` runs both side by side): the same observations,
    rewards, terminated, truncated and infos, batched as SyncVectorEnv batches them
    (``info["holders"]`` (num_envs, K), ``info["delivered"]`` (num_envs,), each with its mask
    ``_holders`` / ``_delivered``; at the steps where games end ``episode_metrics``, a dict of
    arrays zero outside the mask ``_episode_metrics``, and ``is_success``). On a next-step
    autoreset step a game reports its reset (reward 0, its new episode's holders); in same-step
    mode the ended games' last observation and info are in ``info["final_obs"]`` (an object
    array, None elsewhere) and ``info["final_info"]`` (with their ``episode_metrics``), and the
    top-level info is the reset's.
    Game i has its own generator, for its initial states and its transition noise, seeded
    seed + i. ``reset(options=...)`` takes ``"state"`` (one explicit state for every reset game,
    or a list of one per game) and ``"reset_mask"`` (reset only these games; a seed then reseeds
    only them). Every argument of ``reset`` is checked before any game changes.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS,
                "autoreset_mode": AutoresetMode.NEXT_STEP}  # fmt: skip

    def __init__(
        self,
        num_envs: int = 1,
        config: RelayConfig | None = None,
        action_type: str = "continuous",
        autoreset_mode: str | AutoresetMode = "next_step",
        render_mode: str | None = None,
        **game_params: Any,
    ) -> None:
        self.render_mode = check_render_mode(render_mode, ("rgb_array",), "RelayVectorEnv")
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
        self._trails = TraceRecorder(self.engine)
        self._renderer: SceneRenderer | None = None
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
    def _seeds(self, seed: object) -> list[int | None] | None:
        """Every game's seed (None: keep its generator), checked before anything changes: an
        integer s gives game i the seed s + i, a sequence gives one per game."""
        n = self.num_envs
        if seed is None:
            return None
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            base = check_seed(seed, "RelayVectorEnv.reset seed")
            return [base + i for i in range(n)]  # type: ignore[operator]
        if not isinstance(seed, (list, tuple, np.ndarray)):
            raise ValueError(
                f"RelayVectorEnv.reset seed: got {seed!r}; allowed: None, an integer >= 0 (game i "
                f"is seeded seed + i) or a list of {n} integers >= 0 or None (one per game)"
            )
        seeds = list(seed)
        if len(seeds) != n:
            raise ValueError(
                f"RelayVectorEnv.reset seed: got a list of {len(seeds)} seeds; expected {n} "
                "(one per game)"
            )
        return [check_seed(s, f"RelayVectorEnv.reset seed[{i}]") for i, s in enumerate(seeds)]

    def _reset_index(self, mask: object) -> np.ndarray:
        if mask is None:
            return np.arange(self.num_envs)
        mask = np.asarray(mask)
        if mask.dtype != bool or mask.shape != (self.num_envs,):
            raise ValueError(
                f"reset options['reset_mask']: got {mask.dtype} {mask.shape}; "
                f"expected a bool array of shape ({self.num_envs},)"
            )
        if not mask.any():
            raise ValueError(
                "reset options['reset_mask']: all False; it must select at least one game"
            )
        return np.flatnonzero(mask)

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
        parts = []
        for j, s in enumerate(state):
            try:
                parts.append(initial_state_from_dict(self.config, s))
            except ValueError as exc:
                raise ValueError(f"reset options['state'][{j}]: {exc}") from None
        return InitialStates.concatenate(parts)

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every game, or those of ``options["reset_mask"]``; as SyncVectorEnv over RelayEnv,
        a seed reseeds only the games that are reset (game i: seed + i, or seed[i]). Every
        argument is checked before any game changes."""
        options = check_reset_options(options)
        index = self._reset_index(options.get("reset_mask"))
        seeds = self._seeds(seed)
        states = None
        if options.get("state") is not None:
            states = self._explicit(options["state"], index)
        if seeds is not None:
            self._games.seed([seeds[g] for g in index.tolist()], index)
        if states is None:
            states = self._sample(index)
        self.engine.reset(states, index)
        self._restart_trails(index)
        self._needs_reset[index] = False
        self._started = True
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[index] = True
        return global_state(self.engine), self._info(mask)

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
        # restarting games are inactive in the engine: they neither move nor draw noise
        result = self.engine.step(dp, dphi, rng=self._games.rngs)
        self._record_trails()
        ended = result.terminated | result.truncated
        metrics = self._metrics(ended) if ended.any() else None
        if restart.size:
            self.engine.reset(self._sample(restart), restart)
            self._restart_trails(restart)
        info = self._info(np.ones(self.num_envs, dtype=bool))  # a restarted game: its reset info
        if metrics is not None:
            info["episode_metrics"], info["_episode_metrics"] = metrics, ended.copy()
            info["is_success"], info["_is_success"] = metrics["success"].copy(), ended.copy()
        self._needs_reset = ended
        reward = result.reward.copy()
        reward[restart] = 0.0
        return global_state(self.engine), reward, result.terminated, result.truncated, info

    def _step_same_step(self, dp: np.ndarray, dphi: np.ndarray | None):
        result = self.engine.step(dp, dphi, rng=self._games.rngs)
        self._record_trails()
        ended = result.terminated | result.truncated
        final = None
        if ended.any():
            last = global_state(self.engine)  # (n, D): the ended games' final observations
            final_obs = np.full(self.num_envs, None, dtype=object)
            for g in np.flatnonzero(ended).tolist():
                final_obs[g] = last[g].copy()
            final_info = self._info(ended)
            final_info["episode_metrics"] = self._metrics(ended)
            final_info["_episode_metrics"] = ended.copy()
            final_info["is_success"] = final_info["episode_metrics"]["success"].copy()
            final_info["_is_success"] = ended.copy()
            final = (final_obs, final_info)
            restart = np.flatnonzero(ended)
            self.engine.reset(self._sample(restart), restart)
            self._restart_trails(restart)
        info = self._info(np.ones(self.num_envs, dtype=bool))  # an ended game: its reset info
        if final is not None:
            info["final_obs"], info["_final_obs"] = final[0], ended.copy()
            info["final_info"], info["_final_info"] = final[1], ended.copy()
        return global_state(self.engine), result.reward, result.terminated, result.truncated, info

    # ------------------------------------------------------------------ rendering
    def _restart_trails(self, games: np.ndarray) -> None:
        if self.render_mode is not None:
            self._trails.restart(games)

    def _record_trails(self) -> None:
        if self.render_mode is not None:
            self._trails.record()

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One (H, W, 3) uint8 frame per game with ``render_mode="rgb_array"`` (each game's
        episode since its last reset); None, with a warning, without a render mode."""
        if self.render_mode is None:
            gym.logger.warn("RelayVectorEnv.render: no render_mode was given at construction")
            return None
        if self._renderer is None:
            self._renderer = SceneRenderer(self.config)
        return tuple(self._renderer.draw(self._trails.trace(g)) for g in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ infos
    def _info(self, mask: np.ndarray) -> dict[str, Any]:
        """RelayEnv's info of the games in ``mask``, batched as SyncVectorEnv batches infos:
        ``holders`` (num_envs, K) and ``delivered`` (num_envs,), False outside the mask, each
        with its mask under ``_holders`` / ``_delivered``."""
        holders = np.zeros((self.num_envs, self.engine.n_agents), dtype=bool)
        holders[mask] = self.engine.holds[mask]
        delivered = np.zeros(self.num_envs, dtype=bool)
        delivered[mask] = self.engine.w[mask] >= 1
        return {"holders": holders, "_holders": mask.copy(), "delivered": delivered,
                "_delivered": mask.copy()}  # fmt: skip

    def _metrics(self, ended: np.ndarray) -> dict[str, np.ndarray]:
        """The episode metrics of the ended games (zero elsewhere), each with its mask."""
        metrics = self.engine.episode_metrics()
        out: dict[str, np.ndarray] = {}
        for name in METRIC_NAMES:
            column = np.zeros(self.num_envs, dtype=METRIC_TYPES[name])
            column[ended] = metrics[name][ended]
            out[name], out[f"_{name}"] = column, ended.copy()
        return out
