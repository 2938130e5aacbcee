"""The set trainer's learning update in one file: MAPPO-style PPO with the set actor and the
pooled critic of :mod:`relay_gym.models.networks`, on a batch of games of one K.

One iteration (:func:`ppo_iteration`) plays ``n_steps`` steps of the ``n_games`` games with
actions sampled from the actor (one actor shared by all drones), computes GAE(``gae_lambda``)
advantages of the team reward (a truncation at T_max is bootstrapped with the critic's value of
the last state), and runs ``epochs`` passes of ``minibatches`` minibatches of PPO's clipped
objective (each drone's own probability ratio, its game's advantage), a value loss and an
entropy bonus, clipping the gradient norm. Rewards are divided by budget(K + 2; K) during
training only (:func:`reward_scale`), so that the value targets of different K have similar
scales; V and the episode metrics are always the true game's.

Actions: discrete (the actor's logits over SPEC.md's 9 or 27 actions) or continuous (a Gaussian
with a learned state-independent standard deviation, its samples decoded as SPEC.md's
continuous actions, which the engine clips).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from relay_gym.core.actions import ActionDecoder
from relay_gym.core.budget import budget_values
from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.models.networks import SetActor, SetCritic, observe
from relay_gym.training.aids import AidedEngine, TrainingAids


@dataclass(frozen=True)
class PPOSettings:
    """The PPO settings of one iteration (``hyperparams`` of a set-mappo run)."""

    n_steps: int = 32
    """Steps per game and iteration (an iteration is n_games * n_steps game steps)."""
    epochs: int = 4
    minibatches: int = 4
    gae_lambda: float = 0.95
    clip: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5


def reward_scale(config: RelayConfig) -> float:
    """What the training rewards of ``config``'s game are divided by: budget(K + 2; K)."""
    return float(budget_values(config, config.n_agents + 2.0))


class Stage:
    """The training games of one K: an aided engine, its state generator and decoder;
    ``episodes`` (n_games,) continues the games' episode counts (the aids' episode windows) from
    an earlier stage of that K or a checkpoint (:meth:`AidedEngine.resume_episodes`)."""

    def __init__(self, config: RelayConfig, n_games: int, action_type: str, aids: TrainingAids,
                 seed: int, episodes: Any = None) -> None:  # fmt: skip
        self.K = config.n_agents
        self.config = config
        self.n_games = n_games
        self.engine = AidedEngine(config, n_games, aids, seed=seed)
        self.rng = np.random.default_rng([seed, self.K])
        self.decoder = ActionDecoder(config, action_type, name="set actor")
        self.scale = reward_scale(config)
        if episodes is not None:
            self.engine.resume_episodes(episodes)
        self.engine.reset(sample_initial_states(config, n_games, self.rng))
        self.episode_return = np.zeros(n_games)


def ppo_iteration(actor: SetActor, critic: SetCritic, optim: torch.optim.Optimizer,
                  st: Stage, s: PPOSettings, done_steps: int, total_steps: int, recent: deque,
                  device: str = "cpu") -> dict[str, float]:  # fmt: skip
    """One iteration on ``st``'s games after ``done_steps`` of ``total_steps`` game steps (the
    aids' progress, step by step; module docstring);
    ended episodes are appended to ``recent`` as (success, V, T_del, scaled return). Returns the
    mean losses and, when episodes ended, the recent episodes' means."""
    eng, gamma = st.engine, st.config.gamma
    T, G = s.n_steps, st.n_games
    own_buf, ent_buf, act_buf, logp_buf, val_buf = [], [], [], [], []
    rew = np.zeros((T, G))
    done = np.zeros((T, G), dtype=bool)

    def values_now() -> np.ndarray:
        with torch.no_grad():
            return critic(*(x.to(device) for x in observe(eng))).cpu().numpy()

    for t in range(T):
        own, ents = (x.to(device) for x in observe(eng))
        with torch.no_grad():
            dist = actor.distribution(own, ents)
            action = dist.sample()
            value = critic(own, ents)
        own_buf.append(own)
        ent_buf.append(ents)
        act_buf.append(action)
        logp_buf.append(dist.log_prob(action))
        val_buf.append(value)
        eng.progress = min((done_steps + t * G) / total_steps, 1.0)
        result = eng.step(*st.decoder.decode(action.cpu().numpy(), G))
        r = result.reward / st.scale
        st.episode_return += r
        ended = result.terminated | result.truncated
        if result.truncated.any():
            r = r + gamma * values_now() * result.truncated
        rew[t] = r
        done[t] = ended
        if ended.any():
            idx = np.flatnonzero(ended)
            metrics = eng.episode_metrics(idx)
            for j, g in enumerate(idx):
                recent.append((float(metrics["success"][j]), float(metrics["V"][j]),
                               float(metrics["T_del"][j]), st.episode_return[g]))  # fmt: skip
            st.episode_return[idx] = 0.0
            eng.reset(sample_initial_states(st.config, idx.size, st.rng), idx)
    next_value = values_now()
    values = torch.stack(val_buf).cpu().numpy()  # (T, G)
    adv = np.zeros((T, G))
    last = np.zeros(G)
    for t in reversed(range(T)):
        nv = next_value if t == T - 1 else values[t + 1]
        nonterminal = 1.0 - done[t]
        delta = rew[t] + gamma * nv * nonterminal - values[t]
        last = delta + gamma * s.gae_lambda * nonterminal * last
        adv[t] = last
    returns = adv + values
    flat = [torch.from_numpy(a.reshape(-1)).float().to(device) for a in (adv, returns)]
    stats = ppo_update(actor, critic, optim, s, torch.cat(own_buf), torch.cat(ent_buf),
                       torch.cat(act_buf), torch.cat(logp_buf), *flat)  # fmt: skip
    if recent:
        arr = np.array(recent)
        stats.update(success_rate=arr[:, 0].mean(), V_mean=arr[:, 1].mean(),
                     T_del_mean=arr[:, 2].mean(), ep_rew_mean=arr[:, 3].mean())  # fmt: skip
    return stats


def ppo_update(actor: SetActor, critic: SetCritic, optim: torch.optim.Optimizer, s: PPOSettings,
               own: torch.Tensor, ents: torch.Tensor, actions: torch.Tensor,
               logp_old: torch.Tensor, adv: torch.Tensor, returns: torch.Tensor
               ) -> dict[str, Any]:  # fmt: skip
    """PPO's clipped objective, the value loss and the entropy bonus over ``s.epochs`` passes
    of ``s.minibatches`` minibatches; the mean ``policy_loss``, ``value_loss``, ``entropy``."""
    n = own.shape[0]
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    params = list(actor.parameters()) + list(critic.parameters())
    sums = {"policy_loss": 0.0, "value_loss": 0.0, "entropy": 0.0}
    count = 0
    for _ in range(s.epochs):
        perm = torch.randperm(n)
        for mb in perm.chunk(s.minibatches):
            mb = mb.to(own.device)
            dist = actor.distribution(own[mb], ents[mb])
            logp = dist.log_prob(actions[mb])  # (b, K)
            ratio = torch.exp(logp - logp_old[mb])
            a = adv[mb][:, None]
            pg = -torch.min(ratio * a, ratio.clamp(1 - s.clip, 1 + s.clip) * a).mean()
            v = critic(own[mb], ents[mb])
            vl = 0.5 * ((v - returns[mb]) ** 2).mean()
            ent = dist.entropy().mean()
            loss = pg + s.vf_coef * vl - s.ent_coef * ent
            optim.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(params, s.max_grad_norm)
            optim.step()
            sums["policy_loss"] += pg.item()
            sums["value_loss"] += vl.item()
            sums["entropy"] += ent.item()
            count += 1
    return {k: v / count for k, v in sums.items()}
