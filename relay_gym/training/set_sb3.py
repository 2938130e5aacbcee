"""A Stable-Baselines3 features extractor for the set observation (slot view): the DeepSets
encoder of :mod:`relay_gym.evaluation.set_models` over each slot's flat ``"set"`` row.

    from stable_baselines3 import PPO
    from relay_gym import slot_vec_env
    from relay_gym.training.set_sb3 import set_policy_kwargs

    venv = slot_vec_env(64, n_agents=5, observation="set", action_type="discrete")
    model = PPO("MlpPolicy", venv, policy_kwargs=set_policy_kwargs(venv.config))

``relay-train --algo ppo --view slot --set observation=set`` builds its model this way
(:mod:`relay_gym.training.sb3_train`); ``hyperparams.policy_kwargs.features_extractor_kwargs``
reaches the extractor's ``hidden``, ``embed`` and ``nearest``.

A slot's row is ``own_dim + (K - 1) entity_dim`` long (:func:`relay_gym.core.observations.
split_set_rows`); the extractor splits it by the row's own length, so its weights, and those of
SB3's heads on top of its ``embed`` features, do not depend on K: a policy built at one K plays
rows of any other K (:class:`relay_gym.evaluation.sb3_policy.SB3Policy` widens the model's
observation space to the played K). Only without the appended global state
(``with_global_state=False``), whose length is K-shaped.

Which other drones a drone pools
--------------------------------
* ``nearest=None`` (the default): all K - 1 others. Every SB3 batch comes from one VecEnv of one
  K, so this is exactly what a set padded to a maximum size and masked would pool (mean and max
  over the real entries), without the padding or a largest K.
* ``nearest=M``: the M others nearest to the drone (by the entity's ``distance`` field; all of
  them when K - 1 <= M): a fixed-size neighbourhood.

``docs/scaling.md`` ("SB3: which others a drone pools") has the measurement that chose the
default.
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from relay_gym.core.config import RelayConfig
from relay_gym.core.observations import (
    set_entity_fields,
    set_entity_size,
    set_own_size,
    split_set_rows,
)
from relay_gym.evaluation.set_models import SetArch, SetEncoder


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
