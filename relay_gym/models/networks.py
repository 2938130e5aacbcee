"""Team-size-invariant drone policies on the set observation: the networks, their files, and
the harness policy that plays them at any K (needs torch).

:class:`SetEncoder` is a DeepSets encoder (Zaheer et al. 2017) of one drone's set observation
(:func:`relay_gym.core.observations.set_observations`): phi (an MLP) embeds every other drone's
entity row, the embeddings are pooled by their **mean and max** (independent of the set's size,
unlike a sum; an empty set, K = 1, pools to zeros), and rho (an MLP) maps [own features, pooled]
to the drone's embedding. No weight depends on K, so one state dict runs at every K, and the
output is invariant to the order of the other drones. Offsets are squashed first, so drones far
apart at large K stay in the range seen at small K: every 2-D offset p (dp_s, dp_r, dp_jam, dp_i)
becomes (p / (1 + |p|), log(1 + |p|)), the entity distance d becomes log(1 + d); other fields
pass as they are. (BenchMARL 1.5.2's ``Deepsets`` is not used: it is built for one group size,
has no rule for K = 1 and lives inside BenchMARL's experiment machinery.)

* :class:`SetActor`: the shared per-drone policy, (..., K, A): discrete, the logits over SPEC.md's
  discrete actions (9 isotropic, 27 directional); continuous, the mean of a Gaussian over its
  continuous action (A = 2, or 3 directional; the engine clips it) with one learned log standard
  deviation per component.
* :class:`SetCritic`: a centralized critic: each drone's encoder embedding, mean- and max-pooled
  over the K drones, then an MLP: one value per game (...,).
* :class:`SetFeaturesExtractor`: the same encoder over each slot's flat ``"set"`` row for
  Stable-Baselines3's slot view (``PPO("MlpPolicy", venv, policy_kwargs=set_policy_kwargs(
  venv.config))``, as ``relay-train --algo ppo --view slot --set observation=set`` builds it;
  ``hyperparams.policy_kwargs.features_extractor_kwargs`` reaches ``hidden``, ``embed`` and
  ``nearest``). It splits a row (``own_dim + (K - 1) entity_dim``,
  :func:`relay_gym.core.observations.split_set_rows`) by the row's own length, so its weights
  and those of SB3's heads do not depend on K and a policy built at one K plays any other
  (:class:`relay_gym.models.sb3_policy.SB3Policy` widens the observation space), provided the
  K-shaped global state is not appended (``with_global_state=False``). ``nearest=None`` (default)
  pools all K - 1 others (one SB3 batch is one K, so this equals a padded, masked set);
  ``nearest=M`` the M nearest by the entity's ``distance`` (all when K - 1 <= M); the measurement
  that chose the default: ``docs/scaling.md`` ("SB3: which others a drone pools").

The files of set actors are :mod:`relay_gym.models.set_model`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn
from torch.distributions import Categorical, Distribution, Independent, Normal

from relay_gym.core.actions import check_action_type, n_discrete_actions
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.observations import (
    set_entity_fields,
    set_entity_size,
    set_observations,
    set_own_size,
    split_set_rows,
)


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


# ------------------------------------------------------------------------------ SB3
def nearest_entities(entities: torch.Tensor, distance_column: int, m: int) -> torch.Tensor:
    """The ``m`` entities of smallest ``entities[..., distance_column]`` along the set axis
    (-2), nearest first: (..., min(m, S), entity_dim) from (..., S, entity_dim)."""
    if entities.shape[-2] <= m:
        return entities
    idx = torch.topk(entities[..., distance_column], m, dim=-1, largest=False).indices
    return torch.gather(entities, -2, idx.unsqueeze(-1).expand(*idx.shape, entities.shape[-1]))


class SetFeaturesExtractor(BaseFeaturesExtractor):
    """Flat set rows (batch, own_dim + S entity_dim) -> (batch, embed) DeepSets features over
    all S other drones, or over the ``nearest`` of them (module docstring)."""

    def __init__(
        self,
        observation_space: spaces.Box,
        jammer: bool = False,
        directional: bool = False,
        hidden: int = 64,
        embed: int = 64,
        nearest: int | None = None,
    ) -> None:
        super().__init__(observation_space, features_dim=embed)
        if nearest is not None and (isinstance(nearest, bool) or not isinstance(nearest, int)
                                    or nearest < 1):  # fmt: skip
            raise ValueError(f"SetFeaturesExtractor: nearest: got {nearest!r}; allowed: null "
                             "(all other drones) or an integer >= 1")  # fmt: skip
        self.arch = SetArch(jammer, directional, hidden, embed)
        cfg = self.arch.config
        self.own_dim, self.entity_dim = set_own_size(cfg), set_entity_size(cfg)
        self.nearest = nearest
        self.distance_column = set_entity_fields(cfg).index("distance")
        length = int(observation_space.shape[-1])
        if (length - self.own_dim) % self.entity_dim or length < self.own_dim:
            raise ValueError(
                f"SetFeaturesExtractor: rows of length {length} are not set rows of this "
                f"scenario ({self.own_dim} + S * {self.entity_dim}); use observation='set' "
                "without the global state"
            )
        self.encoder = SetEncoder(self.arch)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        own, ents = split_set_rows(observations, self.own_dim, self.entity_dim)
        if self.nearest is not None:
            ents = nearest_entities(ents, self.distance_column, self.nearest)
        return self.encoder(own, ents)


def set_policy_kwargs(
    config: RelayConfig, hidden: int = 64, embed: int = 64, nearest: int | None = None
) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` for a slot VecEnv of ``config`` with ``observation="set"``."""
    return {
        "features_extractor_class": SetFeaturesExtractor,
        "features_extractor_kwargs": {"jammer": config.jammer, "directional": config.directional,
                                      "hidden": hidden, "embed": embed, "nearest": nearest},
    }  # fmt: skip
