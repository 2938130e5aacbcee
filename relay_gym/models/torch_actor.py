"""TorchRL / BenchMARL actors as harness policies: saved with metadata, loaded as a BatchPolicy.

``save_torch_actor(actor, "dir/name.pt", ...)`` writes the actor module (a TensorDict module
reading ``("agents", "observation")`` and writing ``("agents", "action")``, pickled by
``torch.save``: tens of KiB) and, beside it, ``dir/name.meta.json``, what the harness needs::

    {"format": "relay-gym-torch", "version": 1, "algorithm": "mappo", "framework": "benchmarl",
     "scenario": "iso", "n_agents": 3, "observation": "local" | "maddpg",
     "action_type": "continuous" | "discrete", "obs_dim": 11, "horizon_factor": 1.0,
     "game": {...RelayConfig fields...}, "torch_version": "2.13.0", "extra": {...},
     "warm_start": null | {"expert": "planner", ...}}

A relay-train run folder of a TorchRL algorithm is played by its ``final_model.pt``, else
``best_model.pt``, else the newest checkpoint (:mod:`relay_gym.models.run_folder`).

:class:`TorchActorPolicy` builds each active drone's observation of the trained kind
(:func:`relay_gym.core.observations.agent_observations`) and calls the actor once per batch:
deterministic by default (TorchRL's ``DETERMINISTIC`` exploration type: the distribution's mode,
no noise), or sampled (``deterministic=False``) with torch's generator forked and seeded from the
policy's own seed at each step (reproducible; the global torch state untouched). As with SB3
models, another K or scenario is refused. Loading unpickles the module (``weights_only=False``):
load only files you trust.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from relay_gym.core.actions import blank_actions, check_action_type
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.observations import agent_observations, observation_size
from relay_gym.models.envelope import (  # describe: this format's one-line description
    NOT_RECORDED,
    describe,  # noqa: F401
    envelope,
    read_meta_file,
    save_with_metadata,
)
from relay_gym.models.formats import format_named, meta_path
from relay_gym.models.sb3_policy import check_compatible

META_FORMAT = "relay-gym-torch"
META_VERSION = 1
SUFFIX = ".pt"
GROUP = "agents"


def save_torch_actor(
    actor: Any,
    path: str | os.PathLike,
    *,
    config: RelayConfig,
    algorithm: str,
    observation: str,
    action_type: str,
    framework: str = "benchmarl",
    extra: dict[str, Any] | None = None,
    warm_start: Any = NOT_RECORDED,
) -> Path:
    """Save ``actor`` (a TensorDict module) to ``path`` (``.pt`` added if missing) and its
    metadata beside it; returns the ``.pt`` path. ``config`` is the game it was trained on;
    ``warm_start`` as for :func:`relay_gym.models.sb3.save_sb3_model`."""
    import torch

    if observation not in ("local", "maddpg"):
        raise ValueError(f"save_torch_actor: observation {observation!r}; allowed: local, maddpg")
    check_action_type(action_type)
    p = format_named("torch model").model_file(path)
    fields = {"framework": framework, "n_agents": config.n_agents, "observation": observation,
              "action_type": action_type,
              "obs_dim": observation_size(config, observation)}  # fmt: skip
    meta = envelope(META_FORMAT, META_VERSION, config, algorithm=algorithm, fields=fields,
                    versions={"torch_version": torch.__version__}, extra=extra,
                    warm_start=warm_start)  # fmt: skip
    return save_with_metadata(p, meta_path(p), lambda tmp: torch.save(actor, tmp), meta)


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The metadata beside the actor at ``path``; ``ValueError`` if missing or invalid."""
    mp = meta_path(path)
    hint = "save actors with relay_gym.models.torch_actor.save_torch_actor"
    required = ("algorithm", "scenario", "n_agents", "observation", "action_type")
    what = f"torch actor {str(path)!r}"
    meta = read_meta_file(mp, META_FORMAT, META_VERSION, required, what, hint)
    if meta["scenario"] not in SCENARIOS:
        raise ValueError(f"{str(mp)!r}: unknown scenario {meta['scenario']!r}")
    meta.setdefault("view", "agent")  # for check_compatible's messages
    return meta


class TorchActorPolicy:
    """A TorchRL actor playing batches of games (a :class:`relay_gym.core.policy.BatchPolicy`).

    Attributes: ``actor``, ``meta``, ``config``, ``action_type``, ``observation``,
    ``deterministic``.
    """

    def __init__(
        self,
        actor: Any,
        meta: dict[str, Any],
        config: RelayConfig,
        deterministic: bool = True,
        seed: int | None = 0,
    ) -> None:
        check_compatible(meta, config)
        self.actor = actor
        self.meta = meta
        self.config = config
        self.observation = meta["observation"]
        self.action_type = check_action_type(meta["action_type"])
        self.deterministic = bool(deterministic)
        self._rng = np.random.default_rng(seed)

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        """Nothing to do: the actors are memoryless (feed-forward) policies."""

    def _actions(self, obs: np.ndarray) -> np.ndarray:
        import torch
        from tensordict import TensorDict
        from torchrl.envs.utils import ExplorationType, set_exploration_type

        m, K = obs.shape[0], obs.shape[1]
        td = TensorDict(
            {GROUP: TensorDict({"observation": torch.from_numpy(obs)}, batch_size=(m, K))},
            batch_size=(m,),
        )
        kind = ExplorationType.DETERMINISTIC if self.deterministic else ExplorationType.RANDOM
        with torch.no_grad(), set_exploration_type(kind):
            if self.deterministic:
                out = self.actor(td)
            else:
                step_seed = int(self._rng.integers(0, 2**63 - 1))
                with torch.random.fork_rng(devices=[]):
                    torch.manual_seed(step_seed)
                    out = self.actor(td)
        return out.get((GROUP, "action")).detach().cpu().numpy()

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        """Joint actions (n, K, action_dim) in [-1, 1] or (n, K) indices; ended games get 0."""
        n, K = engine.n_envs, engine.n_agents
        active = np.flatnonzero(engine.active)
        out = blank_actions(self.config, self.action_type, n)
        if active.shape[0] == 0:
            return out
        actions = self._actions(agent_observations(engine, self.observation, active))
        if self.action_type == "continuous":
            actions = np.clip(actions, -1.0, 1.0)
        else:
            actions = actions.reshape(active.shape[0], K)  # categorical indices
        out[active] = actions
        return out


def load_torch_policy(
    path: str | os.PathLike,
    config: RelayConfig | None = None,
    deterministic: bool = True,
    seed: int | None = 0,
) -> TorchActorPolicy:
    """Load the actor at ``path`` (a ``.pt`` file, or a run folder played by one:
    :meth:`relay_gym.models.formats.ModelFormat.model_file`) with its metadata; return it as a
    BatchPolicy for ``config`` (None: the trained game)."""
    import torch

    p, meta, config = format_named("torch model").open(path, config, "torch actor")
    check_compatible(meta, config, f"torch actor {str(p)!r}")
    try:
        actor = torch.load(p, map_location="cpu", weights_only=False)
    except ImportError as exc:
        raise ValueError(
            f"torch actor {str(p)!r}: cannot load it ({exc}); install the benchmarl extra"
        ) from None
    return TorchActorPolicy(actor, meta, config, deterministic=deterministic, seed=seed)


#: The format registry's loader.
load_policy = load_torch_policy
