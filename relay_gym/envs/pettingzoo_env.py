"""The relay game as a PettingZoo ``ParallelEnv``: one agent per drone (needs ``pettingzoo``).

## Description
K drones relay a message from the sender base at (0, 0) to the receiver base at (R, 0)
(the rules: docs/game.md). This view is a batch-of-one adapter over
:class:`relay_gym.core.engine.RelayEngine`: the game logic lives there only.

## Agents
``drone_0 .. drone_{K-1}``; all of them act at every step until the game ends, then ``agents``
is empty.

## Action Space (per agent)
``Box(-1, 1, (2,))`` (isotropic) or ``Box(-1, 1, (3,))`` (directional) with
``action_type="continuous"``: dp = sigma_p a[0:2] (clipped onto the ball), dphi = sigma_phi a[2].
``Discrete(9)`` or ``Discrete(27)`` with ``action_type="discrete"`` (docs/game.md, "Actions").

## Observation Space (per agent)
``Box(-inf, inf, (D,), float32)`` with the layout of ``observation`` ("local", "maddpg" or
"global", see :mod:`relay_gym.core.observations`); ``observation_names(agent)`` names every entry.
``state()`` is the global state, in ``state_space``.

## Rewards
Every drone gets the team reward r_t = -cost_t + gamma budget(R; K) [delivered at this step],
whose discounted sum is the episode value V.

## Starting State
``reset(seed=...)`` draws from the initial-state distribution with the env's own generator;
``reset(options={"state": {...}})`` starts from an explicit state
(:func:`relay_gym.core.initial_states.initial_state_from_dict`). Other option keys are ignored.

## Episode End
Termination of every drone on delivery; truncation of every drone at t = T_max without it.
The infos of that last step carry ``episode_metrics`` (success, T_del, D_tot, V, budget).

## Rendering
``render_mode="rgb_array"``: ``render()`` returns the current frame, an (H, W, 3) uint8 array
(the picture of :class:`relay_gym.envs.env.RelayEnv`: bases, jammer, trails, holders);
``render_mode="human"`` draws it in a matplotlib window after every reset and step.

## Arguments
``parallel_env(*, config=None, action_type="continuous", observation="local", render_mode=None,
**game_params)``, ``game_params`` being RelayConfig fields (``n_agents``, ``directional``,
``jammer``, ...).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import logger as gym_logger
from gymnasium import spaces
from pettingzoo import ParallelEnv

from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import initial_state_from_dict, sample_initial_states
from relay_gym.core.observation_spec import ObservationSpec
from relay_gym.core.observations import global_state, global_state_size
from relay_gym.envs.render import (
    RENDER_FPS,
    RENDER_MODES,
    SceneRenderer,
    TraceRecorder,
    check_render_mode,
)
from relay_gym.envs.seeding import check_seed
from relay_gym.envs.view_config import agent_names, config_from_kwargs, metrics_as_python


class RelayParallelEnv(ParallelEnv):
    """The relay game with one PettingZoo agent per drone (see the module docstring)."""

    metadata = {
        "name": "relay_v0",
        "render_modes": list(RENDER_MODES),
        "render_fps": RENDER_FPS,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        *,
        config: RelayConfig | None = None,
        action_type: str = "continuous",
        observation: str = "local",
        render_mode: str | None = None,
        **game_params: Any,
    ) -> None:
        self.render_mode = check_render_mode(render_mode, RENDER_MODES, "parallel_env")
        self.config = config_from_kwargs(config, game_params, "parallel_env")
        #: Every agent's observation layout and action format.
        self.observation_spec = ObservationSpec("agent", observation, False, action_type)
        self.action_type = self.observation_spec.action_type
        self.observation_kind = self.observation_spec.observation
        self.possible_agents = agent_names(self.config.n_agents)
        self.agents: list[str] = []
        self._index = {a: k for k, a in enumerate(self.possible_agents)}
        self._decoder = ActionDecoder(self.config, self.action_type, name="actions")
        self._engine = RelayEngine(self.config, 1)
        self._trails = TraceRecorder(self._engine)
        self._renderer: SceneRenderer | None = None
        self._rng = np.random.default_rng()
        self._obs_space = self.observation_spec.observation_space(self.config)
        self._act_space = self.observation_spec.action_space(self.config)
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = {a: self._act_space for a in self.possible_agents}
        self.state_space = spaces.Box(
            -np.inf, np.inf, (global_state_size(self.config),), dtype=np.float32
        )

    def observation_space(self, agent: str) -> spaces.Space:
        """The observation space of ``agent`` (the same object at every call)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        """The action space of ``agent`` (the same object at every call)."""
        return self.action_spaces[agent]

    @property
    def engine(self) -> RelayEngine:
        """The batch-of-one engine this view drives (read it, do not step it)."""
        return self._engine

    def observation_names(self, agent: str | int = 0) -> list[str]:
        """Name of every entry of ``agent``'s observation (an agent ID or a drone index)."""
        k = self._index[agent] if isinstance(agent, str) else agent
        return self.observation_spec.names(self.config, k)

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Start an episode: drawn with the env's generator, or ``options["state"]``."""
        seed = check_seed(seed, "reset seed")
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        if options and "state" in options:
            states = initial_state_from_dict(self.config, options["state"])
        else:
            states = sample_initial_states(self.config, 1, self._rng)
        self._engine.reset(states)
        self.agents = list(self.possible_agents)
        if self.render_mode is not None:
            self._trails.restart()
            if self.render_mode == "human":
                self.render()
        return self._observations(), {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One step of the game with every live drone's action."""
        if not self.agents:
            raise ValueError("step: the episode has ended (or not started); call reset() first")
        missing = [a for a in self.agents if a not in actions]
        extra = sorted(set(actions) - set(self.agents))
        if missing or extra:
            raise ValueError(
                f"actions: missing agents {missing}, unknown agents {extra}; "
                f"expected exactly {self.agents}"
            )
        dp, dphi = self._decode(actions)
        result = self._engine.step(dp, dphi, self._rng)
        if self.render_mode is not None:
            self._trails.record()
            if self.render_mode == "human":
                self.render()
        obs = self._observations()
        reward = float(result.reward[0])
        terminated, truncated = bool(result.terminated[0]), bool(result.truncated[0])
        agents = self.agents
        rewards = {a: reward for a in agents}
        terminations = {a: terminated for a in agents}
        truncations = {a: truncated for a in agents}
        if terminated or truncated:
            metrics = metrics_as_python(self._engine.episode_metrics(), 0)
            infos = {a: {"episode_metrics": dict(metrics)} for a in agents}
            self.agents = []
        else:
            infos = {a: {} for a in agents}
        return obs, rewards, terminations, truncations, infos

    def _decode(self, actions: dict[str, Any]) -> tuple[np.ndarray, np.ndarray | None]:
        """The engine's (dp, dphi) of the agents' actions; ``ValueError`` naming the first agent
        whose action has the wrong shape or type, is not finite or is out of range."""
        shape = self._act_space.shape
        per_agent = []
        for a in self.possible_agents:
            arr = np.asarray(actions[a])
            if arr.shape != shape:
                raise ValueError(f"actions[{a!r}]: got shape {arr.shape}; expected {shape}")
            per_agent.append(arr)
        try:
            return self._decoder.decode(np.stack(per_agent)[None], 1)
        except ValueError:
            for k, a in enumerate(self.possible_agents):  # find the agent: its action alone
                alone = np.zeros((1, len(per_agent)) + shape, dtype=per_agent[k].dtype)
                alone[0, k] = per_agent[k]
                try:
                    self._decoder.decode(alone, 1)
                except ValueError as exc:
                    raise ValueError(f"actions[{a!r}]: {exc}") from None
            raise

    def _observations(self) -> dict[str, np.ndarray]:
        obs = self.observation_spec.observe(self._engine)[0]  # (K, D)
        return {a: obs[k] for k, a in enumerate(self.possible_agents)}

    def state(self) -> np.ndarray:
        """The global state (global_state_size,) float32 of the current game."""
        return global_state(self._engine)[0]

    def render(self) -> np.ndarray | None:
        """The current frame, (H, W, 3) uint8, with ``render_mode="rgb_array"``; None (after
        drawing it in a window) with ``"human"``; None with a warning without a render mode."""
        if self.render_mode is None:
            gym_logger.warn("parallel_env.render: no render_mode was given at construction")
            return None
        if self._renderer is None:
            self._renderer = SceneRenderer(self.config, human=self.render_mode == "human")
        return self._renderer.draw(self._trails.trace(0))

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def parallel_env(
    *,
    config: RelayConfig | None = None,
    action_type: str = "continuous",
    observation: str = "local",
    render_mode: str | None = None,
    **game_params: Any,
) -> RelayParallelEnv:
    """A PettingZoo ParallelEnv of the relay game (see :class:`RelayParallelEnv`).

    Example: ``parallel_env(n_agents=5, directional=True, jammer=True, action_type="discrete")``;
    ``render_mode="rgb_array"`` makes ``render()`` return frames.
    """
    return RelayParallelEnv(
        config=config,
        action_type=action_type,
        observation=observation,
        render_mode=render_mode,
        **game_params,
    )
