"""Is the actor still looking at the state? Entropy and state dependence on held-out states.

A policy that collapsed (or never learned) plays the same action distribution in every state:
its return can look plausible for a while, its success does not. These diagnostics make that
visible while training, next to success and V:

``actor/entropy``
    mean over held-out states and drones of the entropy (nats) of the drone's action
    distribution: ln 9 = 2.197 for a uniform isotropic discrete policy, ln 27 = 3.296
    directional; for a diagonal Gaussian the entropy of the Gaussian before any squashing.
``actor/p_stay_mean``, ``actor/p_stay_std`` (discrete)
    the probability the drone puts on the motion "stay" (motion index m = 0, any antenna turn),
    its mean and its spread (standard deviation) over the held-out (state, drone) pairs.
``actor/state_dependence``
    discrete: mean over (state, drone) of the total variation distance between that row's action
    distribution and the mean distribution over all rows (0: the same distribution in every
    state; at most 1); continuous: mean over action dimensions of the standard deviation over
    rows of the deterministic action (0: the same action everywhere; at most 1 in [-1, 1]).

The rows are every drone of every held-out initial state (the harness's evaluation game),
observed as the model observes them. Frameworks: SB3 PPO/A2C (categorical or Gaussian), SAC
(Gaussian before tanh), TD3 (deterministic: no entropy); TorchRL actors with a categorical or
normal-like distribution, or deterministic ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import InitialStates
from relay_gym.core.observations import agent_observations


@dataclass(frozen=True)
class ActionDistribution:
    """The action distributions of n rows (drone observations).

    ``probs`` (n, A) for discrete actions; else ``mean`` (n, d) deterministic actions in
    [-1, 1] and ``log_std`` (n, d) (None for a deterministic actor)."""

    probs: np.ndarray | None = None
    mean: np.ndarray | None = None
    log_std: np.ndarray | None = None


def stay_actions(config: RelayConfig) -> np.ndarray:
    """Indices of the discrete actions whose motion is "stay": 0 (isotropic); 0, 1, 2
    (directional: 3 m + n with m = 0)."""
    return np.arange(3) if config.directional else np.arange(1)


def diagnostics_of(dist: ActionDistribution, config: RelayConfig) -> dict[str, float]:
    """The scalars of the module docstring for the rows of ``dist``."""
    if dist.probs is not None:
        p = np.asarray(dist.probs, dtype=np.float64)
        p = p / p.sum(axis=1, keepdims=True)
        logp = np.log(np.where(p > 0, p, 1.0))
        entropy = float(np.mean(-np.sum(p * logp, axis=1)))
        stay = p[:, stay_actions(config)].sum(axis=1)
        tv = 0.5 * np.abs(p - p.mean(axis=0, keepdims=True)).sum(axis=1)
        return {"entropy": entropy, "p_stay_mean": float(stay.mean()),
                "p_stay_std": float(stay.std()), "state_dependence": float(tv.mean())}  # fmt: skip
    mean = np.asarray(dist.mean, dtype=np.float64)
    out = {"state_dependence": float(np.mean(mean.std(axis=0)))}
    if dist.log_std is not None:
        log_std = np.asarray(dist.log_std, dtype=np.float64)
        per_dim = 0.5 * math.log(2 * math.pi * math.e) + log_std
        out["entropy"] = float(np.mean(per_dim.sum(axis=1)))
    return out


def initial_engine(config: RelayConfig, states: InitialStates) -> RelayEngine:
    """An engine with one game per state, reset to those states."""
    engine = RelayEngine(config, len(states))
    engine.reset(states)
    return engine


# ---------------------------------------------------------------------------- frameworks
def sb3_distribution(model: Any, obs: np.ndarray) -> ActionDistribution:
    """The action distributions of an SB3 model for rows ``obs`` (n, D)."""
    import torch

    with torch.no_grad():
        x = torch.as_tensor(obs, dtype=torch.float32)
        policy = model.policy
        if hasattr(policy, "get_distribution"):  # PPO, A2C
            dist = policy.get_distribution(x).distribution
            if hasattr(dist, "probs") and not hasattr(dist, "loc"):
                return ActionDistribution(probs=dist.probs.numpy())
            mean = dist.mean.clamp(-1, 1).numpy()
            return ActionDistribution(mean=mean, log_std=dist.stddev.log().numpy())
        actor = getattr(policy, "actor", None)
        if actor is not None and hasattr(actor, "get_action_dist_params"):  # SAC
            mean, log_std, _ = actor.get_action_dist_params(x)
            return ActionDistribution(mean=torch.tanh(mean).numpy(), log_std=log_std.numpy())
        actions = policy._predict(x, deterministic=True)  # TD3: deterministic
        return ActionDistribution(mean=actions.float().clamp(-1, 1).numpy())


def torch_actor_distribution(actor: Any, obs: np.ndarray) -> ActionDistribution:
    """The action distributions of a TorchRL actor (the BenchMARL group policy) for the drone
    observations ``obs`` (m, K, D); rows are flattened to (m * K, ...)."""
    import torch
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from relay_gym.envs.torchrl_env import GROUP

    m, K = obs.shape[0], obs.shape[1]
    td = TensorDict(
        {GROUP: TensorDict({"observation": torch.from_numpy(obs)}, batch_size=(m, K))},
        batch_size=(m,),
    )
    with torch.no_grad():
        dist = None
        if hasattr(actor, "get_dist"):
            try:
                dist = actor.get_dist(td)
            except Exception:  # a deterministic module: fall back to its actions
                dist = None
        probs = getattr(dist, "probs", None) if dist is not None else None
        if probs is not None:
            return ActionDistribution(probs=probs.reshape(m * K, -1).numpy())
        scale = getattr(dist, "scale", None) if dist is not None else None
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            action = actor(td.clone()).get((GROUP, "action")).float()
        mean = action.reshape(m * K, -1).clamp(-1, 1).numpy()
        log_std = None
        if isinstance(scale, torch.Tensor) and scale.shape[:2] == (m, K):
            log_std = scale.log().reshape(m * K, -1).numpy()
        return ActionDistribution(mean=mean, log_std=log_std)


def policy_diagnostics(policy: Any, config: RelayConfig, states: InitialStates) -> dict[str, float]:
    """The module docstring's scalars for a harness policy (:class:`SB3Policy` with ``model``
    and ``spec``, or :class:`TorchActorPolicy` with ``actor`` and ``observation``) on the
    initial states ``states`` of ``config``; empty for any other policy (a set actor's, a
    controller's)."""
    engine = initial_engine(config, states)
    if hasattr(policy, "model") and hasattr(policy, "spec"):
        if policy.spec.view == "game":
            return {}  # one joint distribution per game: no per-drone rows
        obs = policy.spec.observe(engine)
        dist = sb3_distribution(policy.model, obs.reshape(-1, obs.shape[-1]))
    elif hasattr(policy, "actor") and hasattr(policy, "observation"):
        dist = torch_actor_distribution(
            policy.actor, agent_observations(engine, policy.observation)
        )
    else:
        return {}
    return diagnostics_of(dist, config)
