"""A Stable-Baselines3 features extractor for the set observation (slot view): the DeepSets
encoder of :mod:`relay_gym.evaluation.set_models` over each slot's flat ``"set"`` row.

    from stable_baselines3 import PPO
    from relay_gym import slot_vec_env
    from relay_gym.training.set_sb3 import set_policy_kwargs

    venv = slot_vec_env(64, n_agents=5, observation="set", action_type="discrete")
    model = PPO("MlpPolicy", venv, policy_kwargs=set_policy_kwargs(venv.config))

A slot's row is ``own_dim + (K - 1) entity_dim`` long (:func:`relay_gym.core.observations.
split_set_rows`); the extractor splits it by the row's own length, so its weights, and those of
SB3's heads on top of its ``embed`` features, do not depend on K: a policy's state dict built at
one K loads into the same policy built at another (SB3 still fixes the observation space per
model file, so playing at another K means building the policy there and loading the state dict).
Every slot VecEnv has one K, so no padding or mask is needed. Only without the appended global
state (``with_global_state=False``), whose length is K-shaped.
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from relay_gym.core.config import RelayConfig
from relay_gym.core.observations import set_entity_size, set_own_size, split_set_rows
from relay_gym.evaluation.set_models import SetArch, SetEncoder


class SetFeaturesExtractor(BaseFeaturesExtractor):
    """Flat set rows (batch, own_dim + S entity_dim) -> (batch, embed) DeepSets features."""

    def __init__(
        self,
        observation_space: spaces.Box,
        jammer: bool = False,
        directional: bool = False,
        hidden: int = 64,
        embed: int = 64,
    ) -> None:
        super().__init__(observation_space, features_dim=embed)
        self.arch = SetArch(jammer, directional, hidden, embed)
        cfg = self.arch.config
        self.own_dim, self.entity_dim = set_own_size(cfg), set_entity_size(cfg)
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
        return self.encoder(own, ents)


def set_policy_kwargs(config: RelayConfig, hidden: int = 64, embed: int = 64) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` for a slot VecEnv of ``config`` with ``observation="set"``."""
    return {
        "features_extractor_class": SetFeaturesExtractor,
        "features_extractor_kwargs": {"jammer": config.jammer, "directional": config.directional,
                                      "hidden": hidden, "embed": embed},
    }  # fmt: skip
