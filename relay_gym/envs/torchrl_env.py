"""The relay game as a native batched TorchRL env (needs the ``benchmarl`` extra: torchrl).

## Description
``n_games`` relay games (SPEC.md) stepped together by one
:class:`relay_gym.core.engine.RelayEngine`; this class only converts arrays to tensors and back, so
no rule of the game lives here. One agent group, ``"agents"``, holds the K drones.

## Specs (batch size ``[n_games]``; ``n`` = n_games, K drones)
Keys, shapes and dtypes::

    ("agents", "observation")   (n, K, D) float32   drone k's ``observation``: "local", "maddpg"
                                                    or "set" (relay_gym.core.observations)
    "state"                     (n, G) float32      the global state (centralized critics)
    ("agents", "action")        (n, K) int64        discrete: index 0..8 (0..26 directional)
                                (n, K, 2 or 3)      continuous: a in [-1, 1], float32
    ("agents", "reward")        (n, K, 1) float32   the team reward, the same for every drone
                                                    (each drone's own under a per-drone bonus)
    "done", "terminated",       (n, 1) bool         delivered (terminated) or T_max reached
    "truncated"                                     without delivery (truncated)
    ("episode", name)           (n,) float32        success, V, T_del, D_tot, budget of the
                                                    game's current episode

## The set observation (``observation="set"``, team-size invariant)
``("agents", "observation")`` is the flat set row of the PettingZoo and SB3 views (own features,
then the K - 1 entity blocks, as ``observation_names`` of :mod:`relay_gym.core.observations`
names them), and the same numbers come split, with widths that do not depend on K::

    ("agents", "own")           (n, K, own_dim) float32          drone k's own features
    ("agents", "entities")      (n, K, K - 1, entity_dim) float32   the other drones, ascending
                                                                 index (a per-agent set, e.g.
                                                                 for BenchMARL's Deepsets)
    ("set_state", "globals")    (n, 1 [+ 4]) float32             R, [jammer x, y, dx, dy]
    ("set_state", "drones")     (n, K, 3 [+ 2]) float32          x_k, y_k, [cos, sin phi_k], b_k

own_dim = 7 + 4 jammer + 2 directional, entity_dim = 6 + 2 directional (the set table of
:mod:`relay_gym.core.observations`); ``set_state`` is the set state for centralized critics
(:func:`relay_gym.core.observations.set_state`), next to the K-shaped ``state``. At K = 1 the
entity set is empty (K - 1 = 0).

## Rewards
r_t = -cost_t + gamma budget(R; K) [delivered at this step] (SPEC.md), the team reward, given to
every drone. ``engine_factory`` builds another engine of the same interface: the training code
passes the SB3 path's :class:`relay_gym.training.aids.AidedEngine` (the training aids: the
exchange bonus of all drones added to the team reward while it is paid, or with
``credit="drone"`` each drone's own bonus added to its reward; the curriculum moving new states'
drones into its band); the episode fields always hold the true game's values.

## Episode metrics
``("episode", name)`` is the engine's ``episode_metrics()`` at every step: at a step whose
``done`` is True it is that episode's final success (0/1), V, T_del (T_max when not delivered),
D_tot and budget, which is what :func:`episode_metrics_of` and the BenchMARL task log. Between
ends they are the running values of the episode in progress.

## Starting State and resets
TorchRL resets the games whose ``done`` is set (``"_reset"`` mask), as its collectors do. New
states come from each game's own generator (game i seeded ``seed + i``, as every batched view of
the project, :mod:`relay_gym.envs.seeding`; ``set_seed`` restarts every game), then through the
engine's own reset (the curriculum of an aided engine). ``initial_states_fn`` (a callable
``index -> InitialStates``) replaces the draw, e.g. to replay fixed states.

## Episode End
Termination on delivery; truncation at t = T_max without delivery. A game that has ended stays
at its end (reward 0) until it is reset.

## Arguments
``RelayTorchEnv(n_games, *, config=None, observation="local", action_type="continuous",
seed=None, engine_factory=None, device="cpu", **game_params)``, ``game_params`` being
RelayConfig fields (``n_agents``, ``directional``, ``jammer``, ``horizon_factor``, ...).
``engine_factory(config, n_games, seed)`` returns the engine (default: ``RelayEngine``).
``progress`` (in [0, 1]) is set by the trainer and passed on to an engine that has one.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from relay_gym.core.actions import ActionDecoder, check_action_type, n_discrete_actions
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import METRIC_NAMES, RelayEngine
from relay_gym.core.initial_states import InitialStates
from relay_gym.core.observations import (
    agent_observations,
    check_observation_kind,
    global_state,
    global_state_size,
    observation_size,
    set_entity_size,
    set_own_size,
    set_state,
    set_state_drone_size,
    set_state_globals_size,
    split_set_rows,
)
from relay_gym.envs.seeding import GameGenerators
from relay_gym.envs.view_config import agent_names, config_from_kwargs

#: The agent group of the env (BenchMARL's group map: ``{GROUP: ["drone_0", ...]}``).
GROUP = "agents"
#: The observation kinds a TorchRL agent may see (the global state is the separate ``state``).
AGENT_OBSERVATIONS = ("local", "maddpg", "set")


class RelayTorchEnv(EnvBase):
    """n relay games as one batched TorchRL env (see the module docstring)."""

    def __init__(
        self,
        n_games: int = 1,
        *,
        config: RelayConfig | None = None,
        observation: str = "local",
        action_type: str = "continuous",
        seed: int | None = None,
        engine_factory: Callable[[RelayConfig, int, int | None], RelayEngine] | None = None,
        device: str | torch.device = "cpu",
        **game_params: Any,
    ) -> None:
        if isinstance(n_games, bool) or not isinstance(n_games, (int, np.integer)) or n_games < 1:
            raise ValueError(f"RelayTorchEnv.n_games: got {n_games!r}; allowed: an integer >= 1")
        self.config = config_from_kwargs(config, game_params, "RelayTorchEnv")
        kind = check_observation_kind(observation)
        if kind not in AGENT_OBSERVATIONS:
            raise ValueError(
                f"RelayTorchEnv.observation: got {observation!r}; allowed: 'local', 'maddpg' or "
                "'set' (the global state is always given as 'state')"
            )
        self.observation_kind = kind
        self._set_dims = (set_own_size(self.config), set_entity_size(self.config))
        self.action_type = check_action_type(action_type)
        self.n_games = int(n_games)
        self.n_agents = self.config.n_agents
        self.agent_names = agent_names(self.n_agents)
        self.group_map = {GROUP: list(self.agent_names)}
        super().__init__(device=device, batch_size=torch.Size([self.n_games]))
        self._engine_factory = engine_factory
        self._progress = 0.0
        self.engine = self._make_engine(seed)
        self.initial_states_fn: Callable[[np.ndarray], InitialStates] | None = None
        self._decoder = ActionDecoder(self.config, self.action_type, name="actions")
        self._games = GameGenerators(self.n_games)
        self._noise_rng = np.random.default_rng()
        self._make_specs()
        if seed is not None:
            self.set_seed(seed)

    # ------------------------------------------------------------------ specs
    def _make_specs(self) -> None:
        n, K, cfg = self.n_games, self.n_agents, self.config
        dev = self.device
        D = observation_size(cfg, self.observation_kind)
        G = global_state_size(cfg)
        episode = Composite(
            {name: Unbounded((n,), dtype=torch.float32, device=dev) for name in METRIC_NAMES},
            shape=(n,),
            device=dev,
        )
        agent = {"observation": Unbounded((n, K, D), dtype=torch.float32, device=dev)}
        observed = {"state": Unbounded((n, G), dtype=torch.float32, device=dev)}
        if self.observation_kind == "set":
            agent.update(self._set_agent_specs())
            observed["set_state"] = self._set_state_spec()
        self.observation_spec = Composite(
            {
                GROUP: Composite(agent, shape=(n, K), device=dev),
                **observed,
                "episode": episode,
            },
            shape=(n,),
            device=dev,
        )
        if self.action_type == "discrete":
            action = Categorical(
                n_discrete_actions(cfg), shape=(n, K), dtype=torch.int64, device=dev
            )
        else:
            action = Bounded(-1.0, 1.0, (n, K, cfg.action_dim), dtype=torch.float32, device=dev)
        self.action_spec = Composite(
            {GROUP: Composite(action=action, shape=(n, K), device=dev)}, shape=(n,), device=dev
        )
        self.reward_spec = Composite(
            {
                GROUP: Composite(
                    reward=Unbounded((n, K, 1), dtype=torch.float32, device=dev),
                    shape=(n, K),
                    device=dev,
                )
            },
            shape=(n,),
            device=dev,
        )
        flag = Categorical(2, (n, 1), dtype=torch.bool, device=dev)
        self.done_spec = Composite(
            done=flag.clone(),
            terminated=flag.clone(),
            truncated=flag.clone(),
            shape=(n,),
            device=dev,
        )

    def _set_agent_specs(self) -> dict[str, Unbounded]:
        """Specs of ("agents", "own") and ("agents", "entities") (the set observation, split)."""
        n, K, dev = self.n_games, self.n_agents, self.device
        own, ent = self._set_dims
        return {
            "own": Unbounded((n, K, own), dtype=torch.float32, device=dev),
            "entities": Unbounded((n, K, K - 1, ent), dtype=torch.float32, device=dev),
        }

    def _set_state_spec(self) -> Composite:
        """Spec of "set_state": the game's globals and one entity per drone."""
        n, K, cfg, dev = self.n_games, self.n_agents, self.config, self.device
        return Composite(
            globals=Unbounded((n, set_state_globals_size(cfg)), dtype=torch.float32, device=dev),
            drones=Unbounded((n, K, set_state_drone_size(cfg)), dtype=torch.float32, device=dev),
            shape=(n,),
            device=dev,
        )

    # ------------------------------------------------------------------ engine, seeding
    def _make_engine(self, seed: int | None) -> RelayEngine:
        if self._engine_factory is None:
            return RelayEngine(self.config, self.n_games)
        engine = self._engine_factory(self.config, self.n_games, seed)
        if hasattr(engine, "progress"):
            engine.progress = self._progress
        return engine

    @property
    def aids(self) -> Any:
        """The training aids of the engine (``engine.aids``), or None for the plain game."""
        return getattr(self.engine, "aids", None)

    @property
    def progress(self) -> float:
        """Training progress in [0, 1] (set by the trainer); drives an aided engine's schedules."""
        return self._progress

    @progress.setter
    def progress(self, value: float) -> None:
        if hasattr(self.engine, "progress"):
            self.engine.progress = value  # validated there
        self._progress = float(value)

    def _set_seed(self, seed: int | None) -> None:
        """Game i draws its states from ``np.random.default_rng(seed + i)``; the transition
        noise (when on) and an engine factory's own draws from generators seeded ``seed``. The
        games are restarted (reset the env afterwards)."""
        if seed is None:
            return
        self._games.seed(int(seed))
        self._noise_rng = np.random.default_rng(int(seed))
        if self._engine_factory is not None:
            self.engine = self._make_engine(int(seed))

    # ------------------------------------------------------------------ reset and step
    def _draw(self, index: np.ndarray) -> InitialStates:
        """One new initial state for each game in ``index``."""
        if self.initial_states_fn is not None:
            return self.initial_states_fn(index)
        return self._games.draw(self.config, index)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = None if tensordict is None else tensordict.get("_reset", None)
        if mask is None:
            index = np.arange(self.n_games)
        else:
            index = np.flatnonzero(mask.reshape(self.n_games, -1).any(-1).cpu().numpy())
        if index.size:
            self.engine.reset(self._draw(index), index)
        # reset games are not done; ended games that are not reset keep their end flags
        done = self.engine.done
        terminated = self.engine.w >= 1
        out = self._observe()
        out["done"] = torch.from_numpy(done[:, None].copy())
        out["terminated"] = torch.from_numpy(terminated[:, None].copy())
        out["truncated"] = torch.from_numpy((done & ~terminated)[:, None].copy())
        return self._tensordict(out)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get((GROUP, "action")).detach().cpu().numpy()
        dp, dphi = self._decoder.decode(action, self.n_games)
        engine = self.engine
        result = engine.step(dp, dphi, rng=self._noise_rng)  # team reward (+ bonus if aided)
        K = self.n_agents
        rewards = result.rewards_per_drone(K).astype(np.float32)[:, :, None]  # (n, K, 1)
        out = self._observe()
        out[GROUP]["reward"] = torch.from_numpy(rewards)
        terminated = torch.from_numpy(result.terminated[:, None].copy())
        truncated = torch.from_numpy(result.truncated[:, None].copy())
        out["terminated"] = terminated
        out["truncated"] = truncated
        out["done"] = torch.from_numpy(engine.done[:, None].copy())
        return self._tensordict(out)

    def _observe(self) -> dict[str, Any]:
        """Observations, state and episode fields of every game, as tensors."""
        engine = self.engine
        obs = agent_observations(engine, self.observation_kind)  # (n, K, D) float32
        metrics = engine.episode_metrics()
        episode = {
            name: torch.from_numpy(np.asarray(metrics[name], dtype=np.float32))
            for name in METRIC_NAMES
        }
        out = {
            GROUP: {"observation": torch.from_numpy(obs)},
            "state": torch.from_numpy(global_state(engine)),
            "episode": episode,
        }
        if self.observation_kind == "set":
            own, entities = split_set_rows(obs, *self._set_dims)  # the flat rows, split
            out[GROUP]["own"] = torch.from_numpy(own.copy())  # own storage, not obs's
            out[GROUP]["entities"] = torch.from_numpy(entities.copy())
            glob, drones = set_state(engine)
            out["set_state"] = TensorDict(
                {"globals": torch.from_numpy(glob), "drones": torch.from_numpy(drones)},
                batch_size=self.batch_size,
                device=self.device,
            )
        return out

    def _tensordict(self, out: dict[str, Any]) -> TensorDictBase:
        n, K = self.n_games, self.n_agents
        out[GROUP] = TensorDict(out[GROUP], batch_size=(n, K), device=self.device)
        return TensorDict(out, batch_size=self.batch_size, device=self.device)


def episode_metrics_of(batch: TensorDictBase) -> dict[str, torch.Tensor]:
    """The final metrics of the episodes that end in ``batch`` (a collected rollout of a
    :class:`RelayTorchEnv`): ``{name: (m,) tensor}`` over the m ends, in METRIC_NAMES."""
    done = batch.get(("next", "done")).squeeze(-1)
    return {name: batch.get(("next", "episode", name))[done] for name in METRIC_NAMES}
