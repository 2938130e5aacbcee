"""A warm start for the set trainer: imitate an expert at every K of the stages, then PPO.

The set trainer's counterpart of the slot view's warm start (:mod:`relay_gym.training.imitation`):
:func:`set_demonstrations` plays the expert (the baseline or the planner, both deterministic and
continuous) from ``n_states`` training states of each K, recording every active game's set
observation (own (m, K, own_dim), entities (m, K, K - 1, entity_dim)), the expert's actions in
the actor's format (SPEC.md's continuous action in [-1, 1], or its nearest discrete index:
:func:`relay_gym.training.imitation.discrete_actions`) and the team's return to go divided by
the stage's reward scale (what the critic learns: :class:`relay_gym.training.set_train._Stage`).

:func:`pretrain_set_actor_critic` fits the shared actor and the pooled critic to them, the
rows of all K mixed in one pass of shuffled minibatches (a minibatch holds one K, since the
entity set's size is K - 1): the actor by the squared error of its mean to the expert's action
(continuous) or by the expert action's negative log-likelihood (discrete), the critic by the
squared error of its value to the return; then a continuous actor's log standard deviation is
set to ``log_std``, so that PPO still explores.

Measured on held-out states (docs/probes.md, S1): the discrete actions nearest to the planner's
deliver in 15.5 % of iso K = 3 states (the planner: 100 %), so a discrete set actor cannot
imitate it; a continuous one can.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from relay_gym.core.config import RelayConfig
from relay_gym.evaluation.set_models import SetActor, SetCritic, observe
from relay_gym.training.imitation import discrete_actions, play_expert


@dataclass(frozen=True)
class SetDemonstrations:
    """One K's rows of (game, step): ``own`` (N, K, own_dim), ``entities`` (N, K, K - 1,
    entity_dim), ``actions`` (N, K, d) float32 or (N, K) int64, ``returns`` (N,) the scaled
    team return to go."""

    own: torch.Tensor
    entities: torch.Tensor
    actions: torch.Tensor
    returns: torch.Tensor

    def __len__(self) -> int:
        return int(self.own.shape[0])


def set_demonstrations(
    config: RelayConfig,
    n_states: int,
    seed: int | Sequence[int],
    expert: str,
    action_type: str,
    scale: float,
) -> SetDemonstrations:
    """The ``expert`` played from ``n_states`` states of ``config``'s game drawn with
    ``seed``: set observations, its actions as ``action_type`` and its team return to go
    divided by ``scale``."""
    play = play_expert(config, n_states, seed, expert, observe)
    own = torch.cat([r[0] for r in play.records])
    ents = torch.cat([r[1] for r in play.records])
    cont = np.concatenate(play.actions)  # (N, K, d)
    if action_type == "discrete":
        actions = torch.from_numpy(discrete_actions(config, cont).astype(np.int64))
    else:
        actions = torch.from_numpy(cont.astype(np.float32))
    returns = torch.from_numpy((np.concatenate(play.returns) / scale).astype(np.float32))
    return SetDemonstrations(own, ents, actions, returns)


def pretrain_set_actor_critic(
    actor: SetActor,
    critic: SetCritic,
    demos: dict[int, SetDemonstrations],
    epochs: int,
    batch_size: int,
    learning_rate: float,
    log_std: float,
    seed: int,
) -> list[dict[str, float]]:
    """Fit ``actor`` and ``critic`` to every K's ``demos`` (module docstring) over ``epochs``
    passes; returns each epoch's mean ``actor`` and ``critic`` losses (per row of a
    minibatch)."""
    gen = torch.Generator().manual_seed(int(seed))
    params = list(actor.parameters()) + list(critic.parameters())
    optimiser = torch.optim.Adam(params, lr=learning_rate)
    history = []
    for _ in range(epochs):
        batches = [
            (K, idx)
            for K, d in sorted(demos.items())
            for idx in torch.randperm(len(d), generator=gen).split(batch_size)
        ]
        sums, count = np.zeros(2), 0
        for j in torch.randperm(len(batches), generator=gen).tolist():
            K, idx = batches[j]
            d = demos[K]
            own, ents = d.own[idx], d.entities[idx]
            if actor.continuous:
                actor_loss = ((actor(own, ents) - d.actions[idx]) ** 2).mean()
            else:
                actor_loss = -actor.distribution(own, ents).log_prob(d.actions[idx]).mean()
            critic_loss = ((critic(own, ents) - d.returns[idx]) ** 2).mean()
            optimiser.zero_grad()
            (actor_loss + critic_loss).backward()
            optimiser.step()
            sums += (float(actor_loss.detach()), float(critic_loss.detach()))
            count += 1
        history.append({"actor": sums[0] / count, "critic": sums[1] / count})
    if actor.continuous:
        with torch.no_grad():
            actor.log_std.fill_(log_std)
    return history
