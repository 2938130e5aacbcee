"""The centralized Gymnasium env: one controller chooses the joint action of all K drones."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from relay_gym.core.actions import ActionDecoder, check_action_type, joint_action_space
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import initial_state_from_dict, sample_initial_states
from relay_gym.core.observations import global_state, global_state_size
from relay_gym.envs.render import EpisodeTrace, SceneRenderer
from relay_gym.envs.view_config import config_from_kwargs, metrics_as_python

RESET_OPTION_KEYS = ("state",)


def check_reset_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """The reset options as a dict; a ValueError for an unknown key."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"reset options: got {type(options).__name__}; expected a dict or None")
    unknown = sorted(set(options) - set(RESET_OPTION_KEYS) - {"reset_mask"})
    if unknown:
        raise ValueError(
            f"reset options: unknown keys {unknown}; allowed: {list(RESET_OPTION_KEYS)}"
        )
    return options


class RelayEnv(gym.Env):
    """
    ## Description

    The relay game of Persson et al., "Dynamic one-time delivery of critical data by small and
    sparse UAV swarms", with the rules of the project's SPEC.md. A sender base at (0, 0) holds a
    message that must reach a receiver base at (R, 0). K drones fly (at most ``sigma_p`` per step)
    and pass the message on by radio: a link succeeds when its SINR reaches the threshold, which
    in the isotropic jammer-free game means a distance of at most R_com = 1. The message makes at
    most one hop per step. Every drone pays for motion and antenna steering; the swarm receives
    ``budget(R; K)`` when the message arrives. This env is *centralized*: one agent picks the
    joint action of all drones and sees the global state.

    Four scenarios: isotropic or directional antennas (an L = 2 element array: range sqrt(2) on
    boresight, nothing behind), with or without a jammer that moves inside the capsule of radius
    1.5 around the segment between the bases and weakens every link whose receiver is near it.

    ## Action Space

    ``action_type="continuous"`` (default): ``Box(-1, 1, (K, 2))``, or ``(K, 3)`` when directional.
    Row k is drone k's action: displacement ``sigma_p * a[0:2]`` (scaled onto the disc of radius
    sigma_p if longer) and antenna turn ``sigma_phi * a[2]``.

    ``action_type="discrete"``: ``MultiDiscrete([9] * K)``, or ``[27] * K`` when directional.
    Index ``3 m + n`` (directional) or ``m``: motion m = 0 stays, m >= 1 moves sigma_p at angle
    2 pi (m - 1) / 8; antenna n = 0, 1, 2 turns by -sigma_phi, 0, +sigma_phi.

    ## Observation Space

    The global state, ``Box(-inf, inf, (1 + K * (3 or 5) + (4 if jammer),), float32)``:

    | index                       | entry                                          |
    |-----------------------------|------------------------------------------------|
    | 0                           | R, distance between the bases (R_com)          |
    | per drone k (block of 3/5)  | x_k, y_k, [cos phi_k, sin phi_k], b_k           |
    | last 4 (jammer scenarios)   | jammer x, y, dx, dy                             |

    cos/sin phi are present only in directional scenarios, the jammer block only with the jammer;
    b_k is 1.0 while drone k holds the message. ``relay_gym.core.observations.global_state_names``
    names every index.

    ## Rewards

    ``r_t = -cost_t + gamma * budget(R; K) * [delivered at this step]`` with
    ``cost_t = c_pos * sum_k |dp_k|^2 + c_phi * sum_k dphi_k^2`` (clipped actions, all drones), so
    the discounted return ``sum_t gamma^t r_t`` equals the paper's value V. The budget is SPEC.md's
    table (``budget="table"``, K <= 20) or the project's derived one (``budget="derived"``).

    ## Starting State

    R ~ U[K, K + 4]; drones uniform on the disc of radius 0.6 R around the midpoint, antennas
    uniform in [0, 2 pi), nobody holds the message; jammer uniform on its capsule, moving at
    sigma_j roughly towards the midpoint. ``reset(options={"state": {...}})`` starts from an
    explicit state instead: keys ``R``, ``agent_pos`` (K, 2), ``agent_phi`` (K,; optional when
    isotropic), and ``jammer_pos`` (2,), ``jammer_vel`` (2,) when the jammer is on. A state
    outside SPEC.md (a jammer outside its area C or faster than sigma_j, R <= 0, a wrong number
    of drones, a non-finite number) is refused with a ``ValueError`` naming the field.

    ## Episode End

    Termination: the message reaches the receiver base. Truncation: ``t = T_max`` (``max_steps``)
    = ceil(C_time ((1.1 (K + 4) + 2) / sigma_p + K)) steps without delivery; C_time is
    ``horizon_factor`` (1.5 for evaluation, 1.0 for training). At the end, ``info`` holds
    ``episode_metrics`` = {success, T_del, D_tot, V, budget}. Every step's ``info`` holds
    ``holders`` (bool, (K,)) and ``delivered`` (bool). A step after the end changes nothing and
    reports the end again (the same terminated / truncated, reward 0), with a warning the first
    time, as Gymnasium's own envs do.

    ## Arguments

    ``action_type`` ("continuous" or "discrete"), ``render_mode`` (None, "rgb_array" or "human"),
    and the game: either ``config=RelayConfig(...)`` or its fields as keywords (``n_agents`` = K,
    default 3; ``directional``, ``jammer``, ``horizon_factor`` (1.5), ``sigma_p``, ``gamma``,
    ``budget``, ``noise_pos``, ...), not both: the convention of every view
    (:mod:`relay_gym.envs.view_config`). A bad value raises ``ValueError``.

    ```python
    import gymnasium as gym
    import relay_gym
    env = gym.make("relay_gym/RelayDirJam-v0", n_agents=5, action_type="discrete")
    ```

    ## Registered Configurations

    * ``relay_gym/Relay-v0``: every argument free (isotropic, no jammer by default).
    * ``relay_gym/RelayIso-v0``: isotropic, no jammer.
    * ``relay_gym/RelayIsoJam-v0``: isotropic, with jammer.
    * ``relay_gym/RelayDir-v0``: directional, no jammer.
    * ``relay_gym/RelayDirJam-v0``: directional, with jammer.

    A scenario ID fixes its scenario: ``directional`` or ``jammer`` (or a ``config``) that
    disagrees with it is refused with a ``ValueError``; ``Relay-v0`` takes any.

    ``gymnasium.make_vec(ID, num_envs=N)`` gives the native batched
    :class:`relay_gym.envs.vector_env.RelayVectorEnv` over the same engine.

    ## Version History

    * v0: first version, the rules of SPEC.md.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 8}

    def __init__(
        self,
        config: RelayConfig | None = None,
        action_type: str = "continuous",
        render_mode: str | None = None,
        **game_params: Any,
    ) -> None:
        self.config = config_from_kwargs(config, game_params, "RelayEnv")
        self.action_type = check_action_type(action_type)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode: got {render_mode!r}; allowed: None, {self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        self.engine = RelayEngine(self.config, 1)
        self.max_steps = self.config.max_steps
        self._decoder = ActionDecoder(self.config, self.action_type)
        self.action_space = joint_action_space(self.config, self.action_type)
        size = global_state_size(self.config)
        self.observation_space = spaces.Box(-np.inf, np.inf, (size,), dtype=np.float32)
        self._renderer: SceneRenderer | None = None
        self._trail: list[np.ndarray] = []
        self._jammer_trail: list[np.ndarray] = []
        self._holder_trail: list[np.ndarray] = []
        self._started = False
        #: (terminated, truncated) of the step that ended the episode; None while it runs.
        self._ended: tuple[bool, bool] | None = None
        self._warned_after_end = False

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = check_reset_options(options)
        if options.get("state") is not None:
            states = initial_state_from_dict(self.config, options["state"])
        else:
            states = sample_initial_states(self.config, 1, self.np_random)
        self.engine.reset(states)
        self._started = True
        self._ended = None
        self._warned_after_end = False
        self._trail = [self.engine.pos[0].copy()]
        self._jammer_trail = [self.engine.jam_pos[0].copy()]
        self._holder_trail = [self.engine.holds[0].copy()]
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("RelayEnv.step: call reset() before step()")
        dp, dphi = self._decoder.decode(action, None)
        if self._ended is not None:
            return self._step_after_end()
        result = self.engine.step(dp, dphi, rng=self.np_random)
        terminated = bool(result.terminated[0])
        truncated = bool(result.truncated[0])
        info = self._info()
        if terminated or truncated:
            info["episode_metrics"] = metrics_as_python(self.engine.episode_metrics(), 0)
            info["is_success"] = info["episode_metrics"]["success"]  # SB3 / rl-zoo3 success rate
            self._ended = (terminated, truncated)
        if self.render_mode is not None:
            self._trail.append(self.engine.pos[0].copy())
            self._jammer_trail.append(self.engine.jam_pos[0].copy())
            self._holder_trail.append(self.engine.holds[0].copy())
            if self.render_mode == "human":
                self.render()
        return self._obs(), float(result.reward[0]), terminated, truncated, info

    def _step_after_end(self) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """A step after the episode ended, as Gymnasium's own envs do: warn once, change
        nothing (the end is absorbing: no move, no noise, reward 0) and report the end again."""
        if not self._warned_after_end:
            gym.logger.warn(
                "RelayEnv.step: the episode has already ended (terminated or truncated); the end "
                "is reported again with reward 0. Call reset() to start a new episode."
            )
            self._warned_after_end = True
        terminated, truncated = self._ended  # type: ignore[misc]
        return self._obs(), 0.0, terminated, truncated, self._info()

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("RelayEnv.render: no render_mode was given at construction")
            return None
        if self._renderer is None:
            self._renderer = SceneRenderer(self.config, human=self.render_mode == "human")
        return self._renderer.draw(self.trace())

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ helpers
    def trace(self) -> EpisodeTrace:
        """The current episode so far, for pictures (trails need a render_mode)."""
        e = self.engine
        trail = self._trail or [e.pos[0].copy()]
        return EpisodeTrace(
            R=float(e.R[0]),
            positions=np.stack(trail),
            holders=np.stack(self._holder_trail or [e.holds[0].copy()]),
            phi=e.phi[0].copy(),
            jammer=np.stack(self._jammer_trail)
            if self.config.jammer and self._jammer_trail
            else None,
            t=int(e.t[0]),
            delivered=bool(e.w[0] >= 1),
        )

    def _obs(self) -> np.ndarray:
        return global_state(self.engine)[0]

    def _info(self) -> dict[str, Any]:
        return {"holders": self.engine.holds[0].copy(), "delivered": bool(self.engine.w[0] >= 1)}
