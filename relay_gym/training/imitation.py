"""A warm start for learned policies: imitate an expert, then let RL improve on it.

From scratch, PPO at K >= 3 learns to stand still long before it finds a delivery (moving costs
at once, the budget comes only at the end). The baseline delivers in every state, so its
episodes are demonstrations of the whole task; so are those of the planner
(:mod:`relay_gym.planner`), which delivers wherever the baseline does at a higher V.
:func:`baseline_demonstrations` plays the expert (``"baseline"`` or ``"planner"``) in the engine
from states of a given seed and records, for every drone and step of every
active game, the learner's observation (any :class:`~relay_gym.core.observation_spec.
ObservationSpec` of the slot view), the baseline's action in the learner's action format and the
team's discounted return from that step on. :func:`pretrain_actor_critic` fits an SB3
actor-critic policy (PPO, A2C, and the global-critic policy of
:mod:`relay_gym.training.policies`) to them: maximum likelihood of the baseline's actions for the
actor, the returns for the critic, so that the first RL updates start from a policy that already
delivers and a value function that already knows what delivering is worth.

Actions in the learner's format (SPEC.md, "Actions"): continuous actions are the baseline's own
(in [-1, 1]); discrete ones are the nearest of the 9 motions (stay when the baseline moves less
than half of sigma_p, else the direction closest to its motion) and, when directional, the
antenna index of the sign of its turn (|turn| below a third of sigma_phi is "keep").

The demonstrations are training data from the training distribution (C_time and seed of the
training run): never the fixed evaluation states.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from relay_gym.baseline.policy import BaselinePolicy
from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.core.observation_spec import ObservationSpec


@dataclass(frozen=True)
class Demonstrations:
    """Rows of (drone, step): ``obs`` (N, D) float32, ``actions`` (N, d) float32 (continuous) or
    (N,) int64 (discrete), ``returns`` (N,) the team's discounted return from that step on."""

    obs: np.ndarray
    actions: np.ndarray
    returns: np.ndarray

    def __len__(self) -> int:
        return int(self.obs.shape[0])


def discrete_actions(config: RelayConfig, actions: np.ndarray) -> np.ndarray:
    """(n, K) discrete action indices nearest to continuous actions (n, K, 2 or 3) in [-1, 1]
    (module docstring): motion m (0 = stay, m >= 1 at angle 2 pi (m - 1) / 8), times 3 plus the
    antenna index when directional."""
    a = np.asarray(actions, dtype=np.float64)
    norm = np.hypot(a[..., 0], a[..., 1])
    sector = np.round(np.arctan2(a[..., 1], a[..., 0]) / (np.pi / 4)).astype(np.int64) % 8
    motion = np.where(norm < 0.5, 0, sector + 1)
    if not config.directional:
        return motion
    antenna = np.where(a[..., 2] > 1 / 3, 2, np.where(a[..., 2] < -1 / 3, 0, 1))
    return 3 * motion + antenna


#: Offset of a warm start's demonstration states from the run's seed (they are training
#: states: neither the fixed evaluation sets nor the held-out evaluation states).
WARM_START_SEED_OFFSET = 1_000_003

#: The experts a warm start can imitate (both deterministic, continuous actions).
EXPERTS = ("baseline", "planner")


def make_expert(name: str, config: RelayConfig) -> Any:
    """The expert controller ``name`` (:data:`EXPERTS`) for ``config``'s game."""
    if name == "baseline":
        return BaselinePolicy(config)
    if name == "planner":
        from relay_gym.planner import PlannerPolicy

        return PlannerPolicy(config)
    raise ValueError(f"expert: got {name!r}; allowed: {', '.join(map(repr, EXPERTS))}")


@dataclass(frozen=True)
class ExpertPlay:
    """What :func:`play_expert` recorded, one entry per step t of the batch: ``records[t]``
    (what its ``record`` returned for the games active at t), ``actions[t]`` (m, K, d) the
    expert's continuous actions in [-1, 1] there, ``games[t]`` the indices of those games and
    ``returns[t]`` (m,) the team's discounted return from t on in each of them."""

    records: list[Any]
    actions: list[np.ndarray]
    games: list[np.ndarray]
    returns: list[np.ndarray]


def play_expert(
    config: RelayConfig,
    n_states: int,
    seed: int | Sequence[int],
    expert: str,
    record: Any,
) -> ExpertPlay:
    """Play the ``expert`` (:data:`EXPERTS`) from ``n_states`` states drawn with ``seed``,
    calling ``record(engine, active)`` before every step (the learner's observation of the
    active games) and keeping the expert's actions and the team's returns to go
    (G_t = r_t + gamma G_{t+1} over each game)."""
    if n_states < 1:
        raise ValueError(f"expert demonstrations: n_states {n_states}; allowed: >= 1")
    policy = make_expert(expert, config)
    engine = RelayEngine(config, n_states)
    engine.reset(sample_initial_states(config, n_states, np.random.default_rng(seed)))
    policy.reset_batch(engine, np.arange(n_states))
    records, acts, rewards, games = [], [], [], []
    decoder = ActionDecoder(config, "continuous", name="expert actions")
    while engine.active.any():
        active = np.flatnonzero(engine.active)
        raw = np.asarray(policy.act_batch(engine), dtype=np.float64)  # (n, K, d) in [-1, 1]
        records.append(record(engine, active))
        acts.append(np.clip(raw[active], -1.0, 1.0))
        rewards.append(engine.step(*decoder.decode(raw, n_states)).reward[active])
        games.append(active)
    steps = len(rewards)
    reward_table = np.zeros((steps, n_states))
    for t in range(steps):
        reward_table[t, games[t]] = rewards[t]
    to_go = np.zeros((steps + 1, n_states))
    for t in range(steps - 1, -1, -1):
        to_go[t] = reward_table[t] + config.gamma * to_go[t + 1]
    returns = [to_go[t, games[t]] for t in range(steps)]
    return ExpertPlay(records, acts, games, returns)


def baseline_demonstrations(
    config: RelayConfig,
    spec: ObservationSpec,
    n_states: int,
    seed: int,
    expert: str = "baseline",
) -> Demonstrations:
    """Play the ``expert`` (default the baseline) from ``n_states`` states drawn with ``seed``
    and record every drone's (observation, action, team return to go) at every step of every
    active game."""
    if spec.view != "slot":
        raise ValueError(f"baseline_demonstrations: view {spec.view!r}; allowed: 'slot'")
    play = play_expert(config, n_states, seed, expert, spec.observe)  # (m, K, D) per step
    K = config.n_agents
    returns = np.concatenate([np.repeat(g, K) for g in play.returns])
    all_obs = np.concatenate([o.reshape(-1, o.shape[-1]) for o in play.records])
    cont = np.concatenate([a.reshape(-1, a.shape[-1]) for a in play.actions])
    if spec.action_type == "discrete":
        actions = discrete_actions(config, cont[:, None, :])[:, 0].astype(np.int64)
    else:
        actions = cont.astype(np.float32)
    return Demonstrations(all_obs.astype(np.float32), actions, returns.astype(np.float32))


def _tensors(demos: Demonstrations, device: Any) -> tuple[Any, Any, Any]:
    """The demonstrations' observations, actions and returns as torch tensors on ``device``."""
    import torch as th

    return tuple(th.as_tensor(a, device=device) for a in (demos.obs, demos.actions, demos.returns))


def _shuffled_batches(n: int, batch_size: int, gen: Any) -> Any:
    """Index tensors of one epoch: a random permutation of ``range(n)`` cut into batches."""
    import torch as th

    order = th.randperm(n, generator=gen)
    for start in range(0, n, batch_size):
        yield order[start : start + batch_size]


def pretrain_actor_critic(
    policy: Any,
    demos: Demonstrations,
    epochs: int = 10,
    batch_size: int = 4096,
    learning_rate: float = 1e-3,
    value_weight: float = 0.5,
    seed: int = 0,
    log_std: float | None = -1.0,
) -> dict[str, float]:
    """Fit an SB3 ``ActorCriticPolicy`` to ``demos``: minimise ``-log pi(a | o) + value_weight *
    (V(o) - G)^2`` over ``epochs`` passes in shuffled minibatches (Adam). For a Gaussian actor
    ``log_std`` (if not None) resets the log standard deviation afterwards, so that RL still
    explores. Returns the last epoch's mean losses (``actor``, ``critic``)."""
    import torch as th

    gen = th.Generator().manual_seed(seed)
    obs, acts, rets = _tensors(demos, policy.device)
    optimiser = th.optim.Adam(policy.parameters(), lr=learning_rate)
    policy.set_training_mode(True)
    n = len(demos)
    losses = {"actor": float("nan"), "critic": float("nan")}
    for _ in range(epochs):
        sums, batches = np.zeros(2), 0
        for idx in _shuffled_batches(n, batch_size, gen):
            values, log_prob, _ = policy.evaluate_actions(obs[idx], acts[idx])
            actor = -log_prob.mean()
            critic = th.nn.functional.mse_loss(values.flatten(), rets[idx])
            loss = actor + value_weight * critic
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            sums += (float(actor.detach()), float(critic.detach()))
            batches += 1
        losses = {"actor": sums[0] / batches, "critic": sums[1] / batches}
    if log_std is not None and hasattr(policy, "log_std"):
        with th.no_grad():
            policy.log_std.fill_(log_std)
    policy.set_training_mode(False)
    return losses


def pretrain_off_policy(
    model: Any,
    demos: Demonstrations,
    epochs: int = 10,
    batch_size: int = 4096,
    learning_rate: float = 1e-3,
    seed: int = 0,
) -> dict[str, float]:
    """Fit an SB3 SAC or TD3 ``model`` to continuous ``demos``: the actor's deterministic action
    to the expert's (mean squared error), every critic head to the expert's return from that
    (observation, action) on (the expert's Q), then copy the critic (and actor) into the targets.
    Returns the last epoch's mean losses (``actor``, ``critic``)."""
    import torch as th

    if demos.actions.ndim != 2:
        raise ValueError("pretrain_off_policy: needs continuous actions")
    gen = th.Generator().manual_seed(seed)
    obs, acts, rets = _tensors(demos, model.device)
    actor, critic = model.actor, model.critic
    stochastic = type(model).__name__ == "SAC"
    opt_actor = th.optim.Adam(actor.parameters(), lr=learning_rate)
    opt_critic = th.optim.Adam(critic.parameters(), lr=learning_rate)
    model.policy.set_training_mode(True)
    n = len(demos)
    losses = {"actor": float("nan"), "critic": float("nan")}
    for _ in range(epochs):
        sums, batches = np.zeros(2), 0
        for idx in _shuffled_batches(n, batch_size, gen):
            pred = actor(obs[idx], deterministic=True) if stochastic else actor(obs[idx])
            actor_loss = th.nn.functional.mse_loss(pred, acts[idx])
            opt_actor.zero_grad()
            actor_loss.backward()
            opt_actor.step()
            qs = critic(obs[idx], acts[idx])
            critic_loss = sum(th.nn.functional.mse_loss(q.flatten(), rets[idx]) for q in qs)
            opt_critic.zero_grad()
            critic_loss.backward()
            opt_critic.step()
            sums += (float(actor_loss.detach()), float(critic_loss.detach()) / len(qs))
            batches += 1
        losses = {"actor": sums[0] / batches, "critic": sums[1] / batches}
    model.critic_target.load_state_dict(critic.state_dict())
    if hasattr(model, "actor_target"):
        model.actor_target.load_state_dict(actor.state_dict())
    model.policy.set_training_mode(False)
    return losses
