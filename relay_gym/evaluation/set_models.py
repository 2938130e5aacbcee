"""Team-size-invariant drone policies on the set observation: the networks, their files, and
the harness policy that plays them at any K (needs torch).

Networks
--------
:class:`SetEncoder` is a DeepSets encoder (Zaheer et al. 2017) of one drone's set observation
(:func:`relay_gym.core.observations.set_observations`): phi (an MLP) embeds every other drone's
entity row, the embeddings are pooled by their **mean and max** over the set (both independent of
the set's size, unlike a sum), and rho (an MLP) maps [own features, pooled] to the drone's
embedding. An empty set (K = 1) pools to zeros. No weight depends on K, so one state dict runs at
every K, and the output is invariant to the order of the other drones.

Offsets are squashed before the networks see them, so drones far apart at large K stay inside
the range of inputs seen at small K: every 2-D offset p (dp_s, dp_r, dp_jam, dp_i) becomes
(p / (1 + |p|), log(1 + |p|)) and the entity distance |dp_i| becomes log(1 + |dp_i|); every other
field is passed as it is.

* :class:`SetActor`: the shared per-drone policy for every drone, (..., K, A): with discrete
  actions the logits over SPEC.md's discrete actions (9 isotropic, 27 directional); with
  continuous ones the mean of a Gaussian over SPEC.md's continuous action (A = 2, or 3 when
  directional; the engine clips it), with one learned log standard deviation per component.
* :class:`SetCritic`: a centralized critic that pools the drones: each drone's own encoder
  embedding, mean- and max-pooled over the K drones, then an MLP: one value per game (...,).

BenchMARL 1.5.2's ``Deepsets`` model was the first candidate; it is not used because it checks
its set input against the group size it was built for (so it is rebuilt per K), has no rule for
an empty set (K = 1: its mean is NaN, its max fails) and lives inside BenchMARL's experiment
machinery; the encoder here is the same phi / pool / rho structure in plain torch.

Files
-----
``save_set_model(actor, path, ...)`` writes ``path`` (``.set.pt``: a dict of the actor's state dict
and its architecture, loaded with ``weights_only=True``) and ``<stem>.set.meta.json``::

    {"format": "relay-gym-set", "version": 1, "team_size_invariant": true,
     "scenario": "iso", "observation": "set", "action_type": "discrete",
     "n_agents_seen": [1, 3, 5], "frames_per_k": {"1": ..., "3": ...}, "arch": {...},
     "game": {...RelayConfig fields of the training game...}, "torch_version": "2.13.0",
     "extra": {...}}

:func:`load_set_policy` plays such a file at any K of its scenario (:class:`SetModelPolicy`, a
:class:`~relay_gym.core.policy.BatchPolicy`). relay-eval plays it through the model-format
registry (``relay-eval --policy RUN_DIR_or_FILE.set.pt --agents 7 9 12``: format "set model",
:mod:`relay_gym.evaluation.set_format`), or through the entry point :func:`from_env`::

    RELAY_SET_MODEL=RUN_DIR relay-eval \\
        --policy relay_gym.evaluation.set_models:from_env --agents 7 9 12 ...
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.distributions import Categorical, Distribution, Independent, Normal

from relay_gym.core.actions import blank_actions, check_action_type, n_discrete_actions
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.observations import (
    set_entity_size,
    set_observations,
    set_own_size,
)
from relay_gym.evaluation.set_format import (
    META_FORMAT,
    META_VERSION,
    RUN_MODEL,
    SUFFIX,
    describe,
    is_set_model_path,
    meta_path,
)
from relay_gym.evaluation.set_format import read_metadata as read_set_metadata

#: Environment variable read by :func:`from_env`.
ENV_MODEL = "RELAY_SET_MODEL"


# ------------------------------------------------------------------------------ input squashing
def _columns(jammer: bool, directional: bool) -> tuple[list[int], list[int], list[int]]:
    """(own offset pairs' first columns, entity offset pairs' first columns, entity distance
    columns) of the set layout of :mod:`relay_gym.core.observations`."""
    own_pairs = [0, 2] + ([4] if jammer else [])
    ent_dist = [3 + (2 if directional else 0)]  # dx, dy, [cos, sin], b, then distance
    return own_pairs, [0], ent_dist


def _squash(x: torch.Tensor, pairs: list[int], logs: list[int]) -> torch.Tensor:
    """x with each offset pair p at ``pairs`` replaced by (p / (1 + |p|), log(1 + |p|)) and each
    column at ``logs`` by log(1 + x); other columns unchanged (in order)."""
    parts = []
    c = 0
    cols = sorted([(i, "pair") for i in pairs] + [(i, "log") for i in logs])
    for i, kind in cols:
        if i > c:
            parts.append(x[..., c:i])
        if kind == "pair":
            p = x[..., i : i + 2]
            d = torch.linalg.vector_norm(p, dim=-1, keepdim=True)
            parts += [p / (1.0 + d), torch.log1p(d)]
            c = i + 2
        else:
            parts.append(torch.log1p(x[..., i : i + 1].clamp_min(0.0)))
            c = i + 1
    if c < x.shape[-1]:
        parts.append(x[..., c:])
    return torch.cat(parts, dim=-1)


def _mlp(sizes: list[int], activate_last: bool = False) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2 or activate_last:
            layers.append(nn.Tanh())
    return nn.Sequential(*layers)


def _pool(x: torch.Tensor, dim: int) -> torch.Tensor:
    """[mean, max] over ``dim``; zeros when that dimension is empty."""
    if x.shape[dim] == 0:
        shape = list(x.shape)
        del shape[dim]
        shape[-1] *= 2
        return x.new_zeros(shape)
    return torch.cat([x.mean(dim=dim), x.amax(dim=dim)], dim=-1)


@dataclasses.dataclass(frozen=True)
class SetArch:
    """The architecture of a set actor or critic (everything but the weights)."""

    jammer: bool
    directional: bool
    hidden: int = 64
    """Width of phi's and rho's hidden layers and of the pooled embedding."""
    embed: int = 64
    """Width of the encoder's output."""
    action_type: str = "discrete"
    """``discrete`` (logits) or ``continuous`` (a Gaussian's mean); files written before
    continuous set actors existed have no such field and are discrete."""

    @property
    def config(self) -> RelayConfig:
        """A game of this scenario (K = 1): what the layout sizes depend on."""
        return RelayConfig(n_agents=1, jammer=self.jammer, directional=self.directional)

    @property
    def n_actions(self) -> int:
        """Discrete actions per drone: 9, or 27 when directional."""
        return n_discrete_actions(self.config)

    @property
    def n_outputs(self) -> int:
        """The actor head's width per drone: :attr:`n_actions` logits, or the continuous
        action's 2 (3 when directional) components."""
        if self.action_type == "discrete":
            return self.n_actions
        return 3 if self.directional else 2

    def as_dict(self) -> dict[str, Any]:
        """The fields, as saved in a model file."""
        return dataclasses.asdict(self)


class SetEncoder(nn.Module):
    """DeepSets encoder of one drone's (own, entities): (..., own_dim), (..., S, entity_dim) ->
    (..., embed), invariant to the order of the S entities (module docstring)."""

    def __init__(self, arch: SetArch) -> None:
        super().__init__()
        cfg = arch.config
        self.own_pairs, self.ent_pairs, self.ent_logs = _columns(arch.jammer, arch.directional)
        own_in = set_own_size(cfg) + len(self.own_pairs)
        ent_in = set_entity_size(cfg) + len(self.ent_pairs)
        self.phi = _mlp([ent_in, arch.hidden, arch.hidden], activate_last=True)
        self.rho = _mlp([own_in + 2 * arch.hidden, arch.hidden, arch.embed], activate_last=True)

    def forward(self, own: torch.Tensor, entities: torch.Tensor) -> torch.Tensor:
        """(..., embed) from own (..., own_dim) and entities (..., S, entity_dim)."""
        o = _squash(own, self.own_pairs, [])
        e = _squash(entities, self.ent_pairs, self.ent_logs)
        pooled = _pool(self.phi(e), dim=-2)
        return self.rho(torch.cat([o, pooled], dim=-1))


class SetActor(nn.Module):
    """Shared per-drone policy: its head (..., K, n_outputs) from own (..., K, own_dim) and
    entities (..., K, K - 1, entity_dim): logits (discrete) or a Gaussian's mean (continuous,
    with the state-independent ``log_std``)."""

    def __init__(self, arch: SetArch, log_std: float = 0.0) -> None:
        super().__init__()
        check_action_type(arch.action_type)
        self.arch = arch
        self.encoder = SetEncoder(arch)
        self.head = nn.Linear(arch.embed, arch.n_outputs)
        if self.continuous:
            self.log_std = nn.Parameter(torch.full((arch.n_outputs,), float(log_std)))

    @property
    def continuous(self) -> bool:
        return self.arch.action_type == "continuous"

    def forward(self, own: torch.Tensor, entities: torch.Tensor) -> torch.Tensor:
        return self.head(self.encoder(own, entities))

    def distribution(self, own: torch.Tensor, entities: torch.Tensor) -> Distribution:
        """The action distribution of every drone; ``log_prob`` and ``entropy`` are (..., K)."""
        out = self(own, entities)
        if self.continuous:
            return Independent(Normal(out, self.log_std.exp().expand_as(out)), 1)
        return Categorical(logits=out)

    def deterministic(self, own: torch.Tensor, entities: torch.Tensor) -> torch.Tensor:
        """The most likely action: the arg max index (..., K), or the mean clipped to
        [-1, 1] (..., K, n_outputs)."""
        out = self(own, entities)
        return out.clamp(-1.0, 1.0) if self.continuous else out.argmax(dim=-1)


class SetCritic(nn.Module):
    """Centralized critic pooling the drones: value (...,) from every drone's set observation,
    own (..., K, own_dim) and entities (..., K, K - 1, entity_dim); invariant to renumbering the
    drones."""

    def __init__(self, arch: SetArch) -> None:
        super().__init__()
        self.arch = arch
        self.encoder = SetEncoder(arch)
        self.out = _mlp([2 * arch.embed, arch.hidden, 1])

    def forward(self, own: torch.Tensor, entities: torch.Tensor) -> torch.Tensor:
        per_drone = self.encoder(own, entities)  # (..., K, embed)
        return self.out(_pool(per_drone, dim=-2)).squeeze(-1)


def observe(engine: RelayEngine, index: np.ndarray | None = None) -> tuple[torch.Tensor, ...]:
    """The set observation of the games at ``index`` as torch tensors (own, entities)."""
    own, ents = set_observations(engine, index)
    return torch.from_numpy(own), torch.from_numpy(ents)


# ------------------------------------------------------------------------------ files
def save_set_model(
    actor: SetActor,
    path: str | os.PathLike,
    *,
    config: RelayConfig,
    n_agents_seen: list[int],
    frames_per_k: dict[int, int],
    extra: dict[str, Any] | None = None,
) -> Path:
    """Write the actor's weights and architecture to ``path`` (``.set.pt`` added if missing)
    and its metadata beside it (module docstring); ``config`` is the training game (any of its
    K); returns the path."""
    p = Path(path)
    if not p.name.endswith(SUFFIX):
        p = p.with_name(p.name + SUFFIX)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".tmp")
    torch.save({"arch": actor.arch.as_dict(), "state_dict": actor.state_dict()}, tmp)
    os.replace(tmp, p)
    meta = {
        "format": META_FORMAT,
        "version": META_VERSION,
        "team_size_invariant": True,
        "algorithm": "set-mappo",
        "framework": "relay-gym-set",
        "scenario": config.scenario,
        "observation": "set",
        "action_type": actor.arch.action_type,
        "n_agents_seen": sorted({int(k) for k in n_agents_seen}),
        "frames_per_k": {str(k): int(v) for k, v in sorted(frames_per_k.items())},
        "arch": actor.arch.as_dict(),
        "horizon_factor": config.horizon_factor,
        "game": dataclasses.asdict(config),
        "torch_version": str(torch.__version__),
        "extra": extra or {},
    }
    mp = meta_path(p)
    mp.with_name(mp.name + ".tmp").write_text(json.dumps(meta, indent=2) + "\n")
    os.replace(mp.with_name(mp.name + ".tmp"), mp)
    return p


def load_set_actor(path: str | os.PathLike) -> tuple[SetActor, dict[str, Any]]:
    """(actor in eval mode, metadata) of the set model at ``path`` (file or run folder)."""
    p = Path(path)
    if p.is_dir():
        p = p / RUN_MODEL
    if not p.exists():
        raise ValueError(f"set model: file {str(p)!r} does not exist")
    meta = read_set_metadata(p)
    data = torch.load(p, map_location="cpu", weights_only=True)
    actor = SetActor(SetArch(**data["arch"]))
    actor.load_state_dict(data["state_dict"])
    actor.eval()
    return actor, meta


class SetModelPolicy:
    """A set actor playing batches of games at any K of its scenario (a BatchPolicy):
    deterministic (:meth:`SetActor.deterministic`) by default, else sampled from its own
    generator (continuous samples clipped to [-1, 1])."""

    def __init__(
        self,
        actor: SetActor,
        config: RelayConfig,
        meta: dict[str, Any] | None = None,
        deterministic: bool = True,
        seed: int | None = 0,
    ) -> None:
        arch = actor.arch
        if (config.jammer, config.directional) != (arch.jammer, arch.directional):
            raise ValueError(
                f"set model: trained on jammer={arch.jammer}, directional={arch.directional}; "
                f"the game has scenario {config.scenario!r}"
            )
        self.actor = actor
        self.config = config
        self.meta = meta or {}
        self.action_type = arch.action_type
        self.deterministic = bool(deterministic)
        self._gen = torch.Generator().manual_seed(int(seed or 0))

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        """Nothing to do: the policy is memoryless."""

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        """(n, K) action indices, or (n, K, 2 or 3) continuous actions; ended games get the
        blank action (index 0, or zeros)."""
        out = blank_actions(self.config, self.action_type, engine.n_envs)
        active = np.flatnonzero(engine.active)
        if active.size == 0:
            return out
        own, ents = observe(engine, active)
        with torch.no_grad():
            if self.deterministic:
                actions = self.actor.deterministic(own, ents)
            elif self.actor.continuous:
                mean = self.actor(own, ents)
                noise = torch.randn(mean.shape, generator=self._gen)
                actions = (mean + self.actor.log_std.exp() * noise).clamp(-1.0, 1.0)
            else:
                logits = self.actor(own, ents)
                probs = torch.softmax(logits, dim=-1).reshape(-1, logits.shape[-1])
                actions = torch.multinomial(probs, 1, generator=self._gen).reshape(
                    logits.shape[:-1]
                )
        out[active] = actions.numpy()
        return out


def load_set_policy(
    path: str | os.PathLike,
    config: RelayConfig,
    deterministic: bool = True,
    seed: int | None = 0,
) -> SetModelPolicy:
    """The set model at ``path`` as a BatchPolicy for ``config`` (any K of its scenario)."""
    actor, meta = load_set_actor(path)
    if meta["scenario"] != config.scenario:
        raise ValueError(
            f"set model {str(path)!r}: trained on scenario {meta['scenario']!r}; "
            f"the game is {config.scenario!r}"
        )
    return SetModelPolicy(actor, config, meta, deterministic=deterministic, seed=seed)


def from_env(config: RelayConfig, seed: int = 0) -> SetModelPolicy:
    """Entry point for ``relay-eval --policy relay_gym.evaluation.set_models:from_env``: the set
    model named by the environment variable ``RELAY_SET_MODEL`` (a file or a run folder)."""
    path = os.environ.get(ENV_MODEL)
    if not path:
        raise ValueError(f"set model entry point: set {ENV_MODEL} to a set model file")
    return load_set_policy(path, config, seed=seed)


__all__ = [
    "META_FORMAT", "META_VERSION", "RUN_MODEL", "SUFFIX", "SetActor", "SetArch", "SetCritic",
    "SetEncoder", "SetModelPolicy", "describe", "from_env", "is_set_model_path",
    "load_set_actor", "load_set_policy", "meta_path", "observe",
    "read_set_metadata", "save_set_model",
]  # fmt: skip
