"""Stable-Baselines3 VecEnvs over the batched engine (needs the ``sb3`` extra).

Two views, both subclasses of ``stable_baselines3.common.vec_env.VecEnv`` and both thin adapters
over one :class:`relay_gym.core.engine.RelayEngine` of ``n_games`` games:

* :func:`slot_vec_env` / :class:`RelaySlotVecEnv`: one slot per drone, for one policy shared by
  all drones. ``num_envs = n_games * K``; slot ``g * K + k`` is drone k of game g. A slot
  observes its drone's observation (``observation="local"``, ``"maddpg"`` or ``"global"``) and,
  with ``with_global_state=True``, that observation followed by the game's global state::

      obs[:, :agent_obs_size]   the drone's own observation     (actor input)
      obs[:, agent_obs_size:]   the global state of its game    (centralized-critic input)

  It acts for its drone (``Box(-1, 1, (2 or 3,))`` or ``Discrete(9 or 27)``) and gets the team
  reward (or, under a training layer that pays each drone its own bonus, the drone's reward:
  ``StepResult.drone_reward``). SB3's ``ep_rew_mean`` / ``ep_len_mean`` are team returns and
  lengths: the episode record ``info["episode"]`` is given once per game, in slot ``g * K``
  only.
* :func:`game_vec_env` / :class:`RelayGameVecEnv`: the centralized game batched, one slot per
  game, observation the global state and the joint action (``Box(-1, 1, (K, 2 or 3))`` or
  ``MultiDiscrete([9 or 27] * K)``), as the centralized Gymnasium env, for comparison runs.

End of an episode, as SB3's ``DummyVecEnv`` and ``Monitor`` do it: when a game ends (delivery or
T_max) all its slots are done together, its slots' infos carry ``terminal_observation`` (the
slot's last observation), ``TimeLimit.truncated`` (True for a T_max end without delivery, so SB3
bootstraps it) and ``episode_metrics`` (success, T_del, D_tot, V, budget); the game restarts
from a new initial state, whose observation the step returns.

Seeding: the rule of :mod:`relay_gym.envs.seeding`, game g seeded ``s + g``: ``seed(s)`` (or the
``seed`` argument) restarts the games' generators from there at the next ``reset()``.
``set_options({"state": ...})`` makes the next ``reset()`` start the games from that explicit
state (per game: the option of slot ``g * K``); autoresets always draw.

Rendering: with ``render_mode="rgb_array"``, ``get_images()`` returns one (H, W, 3) uint8 frame
per slot (the picture of :class:`relay_gym.envs.env.RelayEnv`; in the slot view the slot's own
drone is ringed, so the K slots of a game show the same game) and ``render()`` tiles them, as
SB3's ``VecVideoRecorder`` expects; without it ``get_images()`` gives None per slot.

All slots share one engine, so ``get_attr`` / ``set_attr`` / ``env_method`` act on this object
(``get_attr("game_index")`` and ``get_attr("agent_index")`` give the per-slot values) and
``env_is_wrapped`` is False for every slot (no Gymnasium wrapper is involved).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import InitialStates, initial_state_from_dict
from relay_gym.core.observation_spec import ObservationSpec
from relay_gym.core.observations import global_state_size
from relay_gym.envs.render import RENDER_FPS, SceneRenderer, TraceRecorder, check_render_mode
from relay_gym.envs.seeding import GameGenerators, check_seed
from relay_gym.envs.view_config import config_from_kwargs, metrics_as_python

_PER_SLOT_ATTRS = ("game_index", "agent_index")


def _check_n_games(n_games: object) -> int:
    if isinstance(n_games, bool) or not isinstance(n_games, (int, np.integer)) or n_games < 1:
        raise ValueError(f"n_games: got {n_games!r}; allowed: an integer >= 1")
    return int(n_games)


class _RelayBatchVecEnv(VecEnv):
    """What both views share: the engine, the generator, autoreset and the infos."""

    def __init__(
        self,
        n_games: int,
        config: RelayConfig,
        spec: ObservationSpec,
        seed: int | None,
        render_mode: str | None = None,
    ) -> None:
        self.config = config
        #: The observation layout and action format of every slot.
        self.observation_spec = spec
        self.n_games = _check_n_games(n_games)
        self.n_agents = config.n_agents
        self.action_type = spec.action_type
        #: None or "rgb_array" (``get_images()`` / ``render()`` give frames).
        self.render_mode = check_render_mode(render_mode, ("rgb_array",), type(self).__name__)
        slots_per_game = 1 if spec.view == "game" else config.n_agents
        self._spg = slots_per_game
        n_slots = self.n_games * slots_per_game
        slots = np.arange(n_slots)
        self.game_index = slots // slots_per_game  # (num_envs,) game of each slot
        self.agent_index = slots % slots_per_game  # (num_envs,) drone of each slot (0 if joint)
        self.engine = RelayEngine(config, self.n_games)
        self._trails = TraceRecorder(self.engine)
        self._renderer: SceneRenderer | None = None
        self._decoder = ActionDecoder(config, self.action_type, name="actions")
        self._games = GameGenerators(self.n_games, seed)
        self._ep_return = np.zeros(self.n_games)  # undiscounted team return so far
        self._actions: np.ndarray | None = None
        self._t_start = time.time()
        self._blank_infos: list[dict[str, Any]] = [{} for _ in range(n_slots)]
        super().__init__(n_slots, spec.observation_space(config), spec.action_space(config))
        self.metadata["render_fps"] = RENDER_FPS

    # ------------------------------------------------------------------ observations
    def observation_names(self, agent: int = 0) -> list[str]:
        """Name of every entry of drone ``agent``'s slot observation (the global state's in the
        game view; in the slot view its global part, if any, prefixed ``global.``)."""
        return self.observation_spec.names(self.config, agent)

    def _observe(self, index: np.ndarray | None = None) -> np.ndarray:
        """(games, slots_per_game, obs_dim) float32 for the games at ``index`` (all if None)."""
        obs = self.observation_spec.observe(self.engine, index)
        return obs[:, None, :] if obs.ndim == 2 else obs

    def _joint_actions(self, actions: np.ndarray) -> np.ndarray:
        """The engine-batch form (n_games, K, ...) of SB3's per-slot actions."""
        raise NotImplementedError

    # ------------------------------------------------------------------ SB3 API
    def reset(self) -> np.ndarray:
        """Start every game; returns (num_envs, obs_dim) observations."""
        if self._seeds[0] is not None:
            self._games.seed(self._seeds[0])
        states = self._reset_states()
        self._reset_seeds()
        self._reset_options()
        self.engine.reset(states)
        if self.render_mode is not None:
            self._trails.restart()
        self._ep_return[:] = 0.0
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self._observe().reshape(self.num_envs, -1)

    def _reset_states(self) -> InitialStates:
        """One initial state per game: the ``"state"`` option of its first slot, else drawn."""
        options = [self._options[g * self._spg] for g in range(self.n_games)]
        explicit = [o.get("state") if o else None for o in options]
        drawn = self._games.draw(self.config)
        if all(s is None for s in explicit):
            return drawn
        parts = [
            drawn.subset(g) if s is None else initial_state_from_dict(self.config, s)
            for g, s in enumerate(explicit)
        ]
        return InitialStates.concatenate(parts)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise ValueError("step_wait: no actions; call step_async(actions) first")
        dp, dphi = self._decoder.decode(self._joint_actions(self._actions), self.n_games)
        self._actions = None
        result = self.engine.step(dp, dphi, self._games.rngs)  # game g's noise: its generator
        if self.render_mode is not None:
            self._trails.record()
        self._ep_return += result.reward
        obs = self._observe()  # (n_games, spg, obs_dim)
        ended = result.terminated | result.truncated  # (n_games,)
        spg = self._spg
        if spg == 1:  # one slot per game: the team reward
            rewards = result.reward.astype(np.float32)
        else:  # one slot per drone: its own reward (the team's unless a training layer pays)
            rewards = result.rewards_per_drone(spg).astype(np.float32).reshape(-1)
        dones = np.repeat(ended, spg)
        if any(self._blank_infos):  # someone wrote into a blank info: start clean ones
            self._blank_infos = [{} for _ in range(self.num_envs)]
        infos = self._blank_infos.copy()
        if ended.any():
            self._end_episodes(np.flatnonzero(ended), result.truncated, obs, infos)
        return obs.reshape(self.num_envs, -1), rewards, dones, infos

    def _end_episodes(
        self, games: np.ndarray, truncated: np.ndarray, obs: np.ndarray, infos: list[dict]
    ) -> None:
        """Fill the infos of the slots of ``games``, then restart those games (``obs`` too)."""
        spg = self._spg
        terminal = obs[games].copy()  # (m, spg, obs_dim)
        metrics = self.engine.episode_metrics(games)
        returns = self._ep_return[games].copy()
        lengths = self.engine.t[games].copy()
        elapsed = round(time.time() - self._t_start, 6)
        self.engine.reset(self._games.draw(self.config, games), games)
        if self.render_mode is not None:
            self._trails.restart(games)
        self._ep_return[games] = 0.0
        obs[games] = self._observe(games)
        for j, g in enumerate(games.tolist()):
            m = metrics_as_python(metrics, j)
            cut = bool(truncated[g])
            for k in range(spg):
                infos[g * spg + k] = {
                    "terminal_observation": terminal[j, k],
                    "TimeLimit.truncated": cut,
                    "episode_metrics": m,
                }
            infos[g * spg]["episode"] = {"r": float(returns[j]), "l": int(lengths[j]), "t": elapsed}

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Restart the games' generators at the next ``reset()``: game g from ``seed + g``.

        Every slot reports the batch's ``seed`` (the slots of a game share its generator).
        """
        seed = check_seed(seed, "seed")  # refused now, not at every later reset()
        if seed is None:
            seed = int(np.random.default_rng().integers(0, 2**32 - 1))
        self._seeds = [int(seed)] * self.num_envs
        return self._seeds

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        """Options for the next ``reset()`` (SB3's contract), checked now: a dict for every slot
        or a list of ``num_envs`` dicts (or None); a ``"state"`` (read from the first slot of
        each game) must be a valid explicit state. A refused call leaves the options as they
        were, so ``reset()`` keeps working."""
        n = self.num_envs
        if options is None or isinstance(options, dict):
            per_slot = [options or {}] * n
        elif isinstance(options, (list, tuple)):
            if len(options) != n:
                raise ValueError(
                    f"set_options: got a list of {len(options)} options; expected {n} (one per "
                    "slot) or one dict for all"
                )
            per_slot = list(options)
        else:
            raise ValueError(
                f"set_options: got {type(options).__name__}; expected a dict, a list of {n} "
                "dicts, or None"
            )
        for i, o in enumerate(per_slot):
            if o is not None and not isinstance(o, dict):
                raise ValueError(f"set_options: options[{i}] is a {type(o).__name__}; expected "
                                 "a dict or None")  # fmt: skip
        for g in range(self.n_games):
            first = per_slot[g * self._spg]
            if first and first.get("state") is not None:
                try:
                    initial_state_from_dict(self.config, first["state"])
                except ValueError as exc:
                    raise ValueError(f"set_options: game {g}: {exc}") from None
        super().set_options([{} if o is None else o for o in per_slot])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, (int, np.integer)):
            indices = [indices]
        idx = [int(i) for i in indices]
        bad = [i for i in idx if not 0 <= i < self.num_envs]
        if bad:
            raise ValueError(f"indices: got {bad}; allowed: 0..{self.num_envs - 1}")
        return idx

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute for each slot: per-slot for ``game_index`` / ``agent_index``, else the
        shared attribute of this VecEnv (the same object for every slot)."""
        idx = self._indices(indices)
        if attr_name in _PER_SLOT_ATTRS:
            values = getattr(self, attr_name)
            return [int(values[i]) for i in idx]
        value = getattr(self, attr_name)
        return [value for _ in idx]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set a shared attribute. All slots share one engine, so it is set for every slot."""
        if attr_name in _PER_SLOT_ATTRS:
            raise ValueError(f"set_attr: {attr_name!r} is fixed by the slot layout")
        self._indices(indices)
        setattr(self, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        """Call a method of this VecEnv once and return its result for each slot of ``indices``."""
        idx = self._indices(indices)
        result = getattr(self, method_name)(*method_args, **method_kwargs)
        return [result for _ in idx]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """False for every slot: the slots are views of the engine, not wrapped Gymnasium envs.

        (The episode records are the VecEnv's own; SB3's ``evaluate_policy`` then counts each
        slot's episodes from its rewards, which are the team's.)"""
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One (H, W, 3) uint8 frame per slot with ``render_mode="rgb_array"`` (the game of the
        slot; in the slot view with its drone ringed), else None per slot (with a warning)."""
        if self.render_mode != "rgb_array":
            gym.logger.warn(
                f"{type(self).__name__}.get_images: no frames without render_mode='rgb_array' "
                "at construction"
            )
            return [None for _ in range(self.num_envs)]
        if self._renderer is None:
            self._renderer = SceneRenderer(self.config)
        frames = []
        for g in range(self.n_games):
            trace = self._trails.trace(g)
            if self._spg == 1:
                frames.append(self._renderer.draw(trace))
            else:
                frames += [self._renderer.draw(trace, highlight=k) for k in range(self._spg)]
        return frames


class RelaySlotVecEnv(_RelayBatchVecEnv):
    """``n_games`` relay games with one SB3 slot per drone (see the module docstring)."""

    def __init__(
        self,
        n_games: int,
        *,
        config: RelayConfig | None = None,
        action_type: str = "continuous",
        observation: str = "local",
        with_global_state: bool = False,
        seed: int | None = None,
        render_mode: str | None = None,
        **game_params: Any,
    ) -> None:
        config = config_from_kwargs(config, game_params, "slot_vec_env")
        spec = ObservationSpec("slot", observation, with_global_state, action_type)
        self.observation_kind = spec.observation
        self.with_global_state = spec.with_global_state
        #: Length of the drone's own observation: obs[:, :agent_obs_size].
        self.agent_obs_size = spec.agent_size(config)
        #: Length of the global state part: obs[:, agent_obs_size:] (0 without it).
        self.global_state_size = global_state_size(config) if with_global_state else 0
        super().__init__(n_games, config, spec, seed, render_mode)

    def _joint_actions(self, actions: np.ndarray) -> np.ndarray:
        arr = np.asarray(actions)
        n, K = self.n_games, self.n_agents
        if self.action_type == "continuous":
            expected = (self.num_envs, self.config.action_dim)
        else:
            expected = (self.num_envs,)
            if arr.shape == (self.num_envs, 1):  # some SB3 paths keep a trailing axis
                arr = arr[:, 0]
        if arr.shape != expected:
            raise ValueError(f"actions: got shape {arr.shape}; expected {expected}")
        return arr.reshape((n, K) + arr.shape[1:])


class RelayGameVecEnv(_RelayBatchVecEnv):
    """``n_games`` centralized relay games, one SB3 slot per game (see the module docstring)."""

    def __init__(
        self,
        n_games: int,
        *,
        config: RelayConfig | None = None,
        action_type: str = "continuous",
        seed: int | None = None,
        render_mode: str | None = None,
        **game_params: Any,
    ) -> None:
        config = config_from_kwargs(config, game_params, "game_vec_env")
        super().__init__(n_games, config, ObservationSpec.game(action_type), seed, render_mode)

    def _joint_actions(self, actions: np.ndarray) -> np.ndarray:
        return np.asarray(actions)  # (n_games, K, d) or (n_games, K): the decoder checks it


def slot_vec_env(n_games: int, **kwargs: Any) -> RelaySlotVecEnv:
    """An SB3 VecEnv of ``n_games`` games with one slot per drone (``num_envs = n_games * K``);
    the keyword arguments are those of :class:`RelaySlotVecEnv` (``config`` or game fields,
    ``action_type``, ``observation``, ``with_global_state``, ``seed``, ``render_mode``).

    Example: ``slot_vec_env(256, n_agents=9, directional=True, action_type="discrete")``.
    """
    return RelaySlotVecEnv(n_games, **kwargs)


def game_vec_env(n_games: int, **kwargs: Any) -> RelayGameVecEnv:
    """An SB3 VecEnv of ``n_games`` centralized games (global state in, joint action out); the
    keyword arguments are those of :class:`RelayGameVecEnv` (``config`` or game fields,
    ``action_type``, ``seed``, ``render_mode``)."""
    return RelayGameVecEnv(n_games, **kwargs)
