"""The warm start of every relay-train framework: imitate an expert, then let RL improve on it.

From scratch, PPO at K >= 3 learns to stand still long before it finds a delivery (moving costs
at once, the budget comes only at the end), and MAPPO at K = 9 never delivers a sampled episode.
The baseline delivers in every state, so its episodes are demonstrations of the whole task; so
are those of the planner (:mod:`relay_gym.planner`), which delivers wherever the baseline does
at a higher V. One stage serves SB3, BenchMARL and the set trainer:

* :func:`play_expert` plays the expert (``"baseline"`` or ``"planner"``, both deterministic with
  continuous actions) from training states and keeps, at every step of every active game, what
  the learner observes (a framework's ``record``), the expert's actions and the team's
  discounted return to go G_t = r_t + gamma G_{t+1};
* :func:`demonstrations` makes of it the one :class:`Demonstrations` type: named input tensors,
  the actions in the learner's format and the return, one row per (game, step) or per
  (drone, step);
* :func:`fit` is the one fit loop (Adam, shuffled minibatches, one generator): it takes the
  framework's loss (a function of a minibatch of rows) and returns every epoch's mean losses;
* :func:`warm_start_seed` is the one seed rule: the demonstrations come from training states of
  the run's seed plus :data:`WARM_START_SEED_OFFSET` (neither the fixed evaluation sets nor the
  held-out states), and the fit's shuffling from the run's seed.

Actions in the learner's format (SPEC.md, "Actions"): continuous actions are the expert's own
(in [-1, 1]); discrete ones are the nearest of the 9 motions (stay when the expert moves less
than half of sigma_p, else the direction closest to its motion) and, when directional, the
antenna index of the sign of its turn (|turn| below a third of sigma_phi is "keep").
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.training.setting_values import EXPERTS

#: Offset of a warm start's demonstration states from the run's seed (module docstring).
WARM_START_SEED_OFFSET = 1_000_003


def warm_start_seed(run_seed: int) -> int:
    """The seed of a run's demonstration states (the one rule of every framework)."""
    return int(run_seed) + WARM_START_SEED_OFFSET


def discrete_actions(config: RelayConfig, actions: np.ndarray) -> np.ndarray:
    """(..., ) discrete action indices nearest to continuous actions (..., 2 or 3) in [-1, 1]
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


def make_expert(name: str, config: RelayConfig) -> Any:
    """The expert controller ``name`` (baseline | planner) for ``config``'s game."""
    if name == "baseline":
        from relay_gym.baseline.policy import BaselinePolicy

        return BaselinePolicy(config)
    if name == "planner":
        from relay_gym.planner import PlannerPolicy

        return PlannerPolicy(config)
    raise ValueError(f"expert: got {name!r}; allowed: {', '.join(map(repr, EXPERTS))}")


@dataclass(frozen=True)
class ExpertPlay:
    """What :func:`play_expert` recorded, one entry per step t of the batch: ``records[t]``
    (what its ``record`` returned for the games active at t), ``actions[t]`` (m, K, d) the
    expert's continuous actions in [-1, 1] there and ``returns[t]`` (m,) the team's discounted
    return from t on in each of them."""

    records: list[Any]
    actions: list[np.ndarray]
    returns: list[np.ndarray]


def play_expert(
    config: RelayConfig, n_states: int, seed: int | Sequence[int], expert: str, record: Any
) -> ExpertPlay:
    """Play the ``expert`` from ``n_states`` states drawn with ``seed``, calling
    ``record(engine, active)`` before every step and keeping the expert's actions and the
    team's returns to go (module docstring)."""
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
    return ExpertPlay(records, acts, [to_go[t, games[t]] for t in range(steps)])


@dataclass(frozen=True)
class Demonstrations:
    """Rows of expert play: ``inputs`` (name -> tensor, rows first: what the learner's networks
    read), ``actions`` (rows, ..., d) float32 continuous or (rows, ...) int64 discrete, and
    ``returns`` (rows,) float32, the team's discounted return to go (divided by a framework's
    reward scale where it trains on scaled rewards)."""

    inputs: Mapping[str, torch.Tensor]
    actions: torch.Tensor
    returns: torch.Tensor

    def __len__(self) -> int:
        return int(self.returns.shape[0])

    def rows(self, idx: torch.Tensor) -> Demonstrations:
        """The rows ``idx``."""
        return Demonstrations({k: v[idx] for k, v in self.inputs.items()}, self.actions[idx],
                              self.returns[idx])  # fmt: skip

    def to(self, device: str | torch.device) -> Demonstrations:
        """The same rows on ``device``."""
        return Demonstrations({k: v.to(device) for k, v in self.inputs.items()},
                              self.actions.to(device), self.returns.to(device))  # fmt: skip


def demonstrations(
    config: RelayConfig,
    n_states: int,
    seed: int | Sequence[int],
    expert: str,
    record: Callable[[Any, np.ndarray], Mapping[str, Any]],
    action_type: str,
    per_drone: bool = False,
    scale: float = 1.0,
) -> Demonstrations:
    """The ``expert`` played from ``n_states`` states of ``config``'s game drawn with ``seed``
    (:func:`play_expert`); ``record(engine, active)`` gives the inputs of the active games
    ((m, K, ...) arrays or tensors by name). One row per (game, step), or with ``per_drone``
    per (drone, step) (inputs and actions of shape (m * K, ...), the return repeated per drone);
    the actions as ``action_type``; the returns divided by ``scale``."""
    play = play_expert(config, n_states, seed, expert, record)
    names = list(play.records[0]) if play.records else []
    inputs = {n: torch.cat([torch.as_tensor(np.asarray(r[n])) for r in play.records]).float()
              for n in names}  # fmt: skip
    cont = np.concatenate(play.actions)  # (N, K, d)
    returns = np.concatenate(play.returns) / scale
    if action_type == "discrete":
        actions = torch.from_numpy(discrete_actions(config, cont).astype(np.int64))
    else:
        actions = torch.from_numpy(cont.astype(np.float32))
    if per_drone:
        K = config.n_agents
        inputs = {n: v.reshape(-1, *v.shape[2:]) for n, v in inputs.items()}
        actions = actions.reshape(-1, *actions.shape[2:])
        returns = np.repeat(returns, K)
    return Demonstrations(inputs, actions, torch.from_numpy(returns.astype(np.float32)))


#: A framework's imitation loss: a minibatch of rows -> (the loss to minimise, its named parts).
Loss = Callable[[Demonstrations], tuple[torch.Tensor, dict[str, torch.Tensor]]]


def fit(
    groups: Sequence[Demonstrations],
    loss: Loss,
    params: Sequence[torch.nn.Parameter],
    epochs: int,
    batch_size: int,
    learning_rate: float,
    seed: int,
) -> list[dict[str, float]]:
    """Minimise ``loss`` over ``epochs`` passes of shuffled minibatches of ``batch_size`` rows
    (Adam at ``learning_rate`` on ``params``; shuffling from ``seed``). A minibatch holds the
    rows of one group (the set trainer's groups are its K, whose entity sets differ in size);
    with several groups their minibatches are played in a shuffled order. Returns every epoch's
    mean of each named part of the loss, per minibatch."""
    gen = torch.Generator().manual_seed(int(seed))
    optimiser = torch.optim.Adam(list(dict.fromkeys(params)), lr=learning_rate)  # shared once
    history = []
    for _ in range(epochs):
        batches = [(i, idx) for i, d in enumerate(groups)
                   for idx in torch.randperm(len(d), generator=gen).split(batch_size)]  # fmt: skip
        order = torch.randperm(len(batches), generator=gen).tolist() if len(groups) > 1 else (
            range(len(batches)))  # fmt: skip
        sums: dict[str, float] = {}
        for j in order:
            i, idx = batches[j]
            total, parts = loss(groups[i].rows(idx.to(groups[i].returns.device)))
            optimiser.zero_grad()
            total.backward()
            optimiser.step()
            for name, value in parts.items():
                sums[name] = sums.get(name, 0.0) + float(value.detach())
        history.append({name: value / max(len(batches), 1) for name, value in sums.items()})
    return history
