"""A warm start for BenchMARL's MAPPO and IPPO: imitate an expert, then let PPO improve on it.

The BenchMARL counterpart of the slot view's warm start (:mod:`relay_gym.training.imitation`)
and the set trainer's (:mod:`relay_gym.training.set_warm_start`). From scratch MAPPO at K = 9
and in the directional scenarios never delivers a sampled training episode, so it never sees
the budget (docs/probes.md, N1 to N3); started from an actor that already delivers, PPO only has
to improve on it.

:func:`marl_demonstrations` plays the expert (the baseline or the planner, deterministic and
continuous) from ``n_states`` training states, recording at every step of every active game the
agents' observations (what :class:`relay_gym.envs.torchrl_env.RelayTorchEnv` gives as
``("agents", "observation")``), the global state (its ``"state"``, the centralized critic's
input), the expert's actions (SPEC.md's continuous action in [-1, 1]) and the team's discounted
return to go (each drone's value target: without aids every drone is paid the team reward).

:func:`pretrain_benchmarl_ppo` fits a BenchMARL PPO loss module's actor and critic to them in
shuffled minibatches (Adam): the actor's deterministic action (the TanhNormal's, what every
evaluation plays) by its squared error to the expert's, its scale towards ``exp(log_std)`` (so
that PPO still explores, but near the expert), the critic's value of every drone by its squared
error to the return. Both are updated in place, so BenchMARL's collector and optimisers see the
warm-started weights.

Continuous actions only: the discrete actions nearest to the planner's deliver in 15.5 % of iso
K = 3 states (docs/probes.md, S1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from relay_gym.core.config import RelayConfig
from relay_gym.core.observations import agent_observations, global_state
from relay_gym.training.imitation import play_expert


@dataclass(frozen=True)
class MarlDemonstrations:
    """Rows of (game, step): ``obs`` (N, K, D), ``state`` (N, G), ``actions`` (N, K, d) in
    [-1, 1] and ``returns`` (N,) the team's discounted return to go, all float32."""

    obs: torch.Tensor
    state: torch.Tensor
    actions: torch.Tensor
    returns: torch.Tensor

    def __len__(self) -> int:
        return int(self.obs.shape[0])


def marl_demonstrations(
    config: RelayConfig,
    observation: str,
    n_states: int,
    seed: int | Sequence[int],
    expert: str,
) -> MarlDemonstrations:
    """The ``expert`` played from ``n_states`` states of ``config``'s game drawn with ``seed``:
    the ``observation`` of every drone ("local" or "maddpg"), the global state, the expert's
    continuous actions and the team's return to go, one row per (game, step)."""

    def record(engine: Any, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return agent_observations(engine, observation)[active], global_state(engine)[active]

    play = play_expert(config, n_states, seed, expert, record)
    obs = np.concatenate([r[0] for r in play.records]).astype(np.float32)
    state = np.concatenate([r[1] for r in play.records]).astype(np.float32)
    actions = np.concatenate(play.actions).astype(np.float32)
    returns = np.concatenate(play.returns).astype(np.float32)
    return MarlDemonstrations(*(torch.from_numpy(a) for a in (obs, state, actions, returns)))


def _batch(demos: MarlDemonstrations, idx: torch.Tensor, group: str) -> Any:
    """The rows ``idx`` as the TensorDict a BenchMARL actor and critic read."""
    from tensordict import TensorDict

    m, K = int(idx.numel()), int(demos.obs.shape[1])
    agents = TensorDict({"observation": demos.obs[idx]}, batch_size=(m, K))
    return TensorDict({group: agents, "state": demos.state[idx]}, batch_size=(m,))


def pretrain_benchmarl_ppo(
    loss: Any,
    group: str,
    demos: MarlDemonstrations,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    log_std: float,
    seed: int,
) -> list[dict[str, float]]:
    """Fit the actor and critic of a BenchMARL PPO ``loss`` (its ``actor_network`` with a
    TanhNormal head, its ``critic_network``) to ``demos`` over ``epochs`` passes (module
    docstring); returns each epoch's mean ``actor``, ``scale`` and ``critic`` losses."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    actor, critic = loss.actor_network, loss.critic_network
    params = [p for p in (*actor.parameters(), *critic.parameters()) if p.requires_grad]
    optimiser = torch.optim.Adam(params, lr=learning_rate)
    gen = torch.Generator().manual_seed(int(seed))
    target_scale = float(np.exp(log_std))
    history = []
    for _ in range(epochs):
        sums, count = np.zeros(3), 0
        for idx in torch.randperm(len(demos), generator=gen).split(batch_size):
            td = _batch(demos, idx, group)
            with set_exploration_type(ExplorationType.DETERMINISTIC):
                out = actor(td)
            action_loss = ((out.get((group, "action")) - demos.actions[idx]) ** 2).mean()
            scale_loss = ((out.get((group, "scale")) - target_scale) ** 2).mean()
            value = critic(td).get((group, "state_value")).squeeze(-1)  # (m, K)
            critic_loss = ((value - demos.returns[idx, None]) ** 2).mean()
            optimiser.zero_grad()
            (action_loss + scale_loss + critic_loss).backward()
            optimiser.step()
            sums += (float(action_loss.detach()), float(scale_loss.detach()),
                     float(critic_loss.detach()))  # fmt: skip
            count += 1
        history.append(
            dict(zip(("actor", "scale", "critic"), (sums / count).tolist(), strict=True))
        )
    return history
