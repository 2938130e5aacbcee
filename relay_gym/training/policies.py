"""A PPO/A2C policy for the slot view whose critic sees the global state (``--critic global``).

The slot view with ``with_global_state=True`` gives each slot ``[own observation | global
state]`` (:mod:`relay_gym.envs.sb3_vec_env`). :class:`GlobalCriticPolicy` splits it: the actor
(policy network) reads only ``obs[:, :agent_obs_size]``, the drone's own observation, and the
critic (value network) only ``obs[:, agent_obs_size:]``, the game's global state. So it is MAPPO
in SB3 terms: one actor shared by the drones, a centralized critic for training. Only the actor
is used to act (``predict`` / ``get_distribution``); the harness still feeds the whole slot
observation, of which the actor reads its part.
"""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


class SliceFeatures(BaseFeaturesExtractor):
    """Features = ``obs[:, start:stop]`` (no parameters)."""

    def __init__(self, observation_space: spaces.Box, start: int, stop: int) -> None:
        super().__init__(observation_space, stop - start)
        self.start, self.stop = start, stop

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return observations[:, self.start : self.stop]


def _mlp(in_dim: int, sizes: list[int], activation: type[nn.Module]) -> tuple[nn.Module, int]:
    layers: list[nn.Module] = []
    for size in sizes:
        layers += [nn.Linear(in_dim, size), activation()]
        in_dim = size
    return nn.Sequential(*layers), in_dim


class SplitMlpExtractor(nn.Module):
    """Separate actor and critic MLPs on inputs of different sizes (SB3's MlpExtractor API)."""

    def __init__(
        self, pi_dim: int, vf_dim: int, net_arch: Any, activation_fn: type[nn.Module]
    ) -> None:
        super().__init__()
        if isinstance(net_arch, dict):
            pi_sizes, vf_sizes = list(net_arch.get("pi", [])), list(net_arch.get("vf", []))
        else:
            pi_sizes = vf_sizes = list(net_arch)
        self.policy_net, self.latent_dim_pi = _mlp(pi_dim, pi_sizes, activation_fn)
        self.value_net, self.latent_dim_vf = _mlp(vf_dim, vf_sizes, activation_fn)

    def forward(self, features: tuple[th.Tensor, th.Tensor]) -> tuple[th.Tensor, th.Tensor]:
        pi_features, vf_features = features
        return self.forward_actor(pi_features), self.forward_critic(vf_features)

    def forward_actor(self, features: th.Tensor) -> th.Tensor:
        return self.policy_net(features)

    def forward_critic(self, features: th.Tensor) -> th.Tensor:
        return self.value_net(features)


class GlobalCriticPolicy(ActorCriticPolicy):
    """Actor on the drone's observation, critic on the global state (module docstring).

    Args (besides ActorCriticPolicy's): ``agent_obs_size``, the length of the drone's own
    observation at the start of each slot observation (``RelaySlotVecEnv.agent_obs_size``).
    """

    def __init__(self, *args: Any, agent_obs_size: int, **kwargs: Any) -> None:
        self.agent_obs_size = int(agent_obs_size)
        kwargs["share_features_extractor"] = False
        super().__init__(*args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        a, d = self.agent_obs_size, int(self.observation_space.shape[0])
        if not 0 < a < d:
            raise ValueError(
                f"GlobalCriticPolicy: agent_obs_size {a} must split the slot observation of "
                f"length {d} (train on slot_vec_env(..., with_global_state=True))"
            )
        self.pi_features_extractor = SliceFeatures(self.observation_space, 0, a)
        self.vf_features_extractor = SliceFeatures(self.observation_space, a, d)
        self.mlp_extractor = SplitMlpExtractor(a, d - a, self.net_arch, self.activation_fn)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["agent_obs_size"] = self.agent_obs_size
        return data
