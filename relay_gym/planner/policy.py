"""``PlannerPolicy``: score every candidate controller from the current state, play the best.

At ``reset_batch(engine, index)`` (the start of an episode, or a takeover in the middle of one)
the planner plays every candidate of :func:`relay_gym.planner.candidates.candidates` from the
current state of each game in one scratch engine (:mod:`relay_gym.planner.scoring`) and picks
per game the candidate with the highest executed V among those that deliver (the baseline when
none does better: ties go to the earlier candidate, and the baseline is first). It then plays
the chosen candidate in the real engine. Every candidate is deterministic and closed-loop, and
the game is deterministic, so the live episode is the scored one: the planner delivers wherever
the baseline does (in every state, the baseline's guarantee) and its V is never below the
baseline's from the same state.

With transition noise on (``noise_pos`` or ``noise_phi`` > 0) a scored episode is no promise,
so the planner plays the baseline's rules, the candidate whose delivery does not rest on the
scoring (it reacts to the state at every step and re-plans at its deadlines).
"""

from __future__ import annotations

import numpy as np

from relay_gym.baseline.executor import PlanExecutor
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.planner.candidates import Candidate, candidates
from relay_gym.planner.scoring import (
    configure,
    encode_actions,
    plans_by_hop,
    score_candidates,
    subset_plan,
)


class PlannerPolicy:
    """The planner (module docstring) as a :class:`~relay_gym.core.policy.BatchPolicy`,
    continuous actions.

    Args:
        config: the game's parameters.
        cands: the candidate set (default: :func:`~relay_gym.planner.candidates.candidates`);
            the first should be the baseline, which the planner falls back on.

    Attributes:
        choice: (n,) int, index into ``cands`` of the candidate each game of the last engine
            plays (-1 before it is planned).
        scored_V: (n,) the executed V that candidate scored (NaN before planning / with noise).
    """

    action_type = "continuous"

    def __init__(self, config: RelayConfig, cands: list[Candidate] | None = None) -> None:
        self.config = config
        self.cands = candidates(config) if cands is None else list(cands)
        if not self.cands:
            raise ValueError("PlannerPolicy: cands is empty; give at least the baseline")
        self._executor: PlanExecutor | None = None
        self.choice = np.zeros(0, dtype=np.int64)
        self.scored_V = np.zeros(0)

    @property
    def noisy(self) -> bool:
        return self.config.noise_pos > 0 or self.config.noise_phi > 0

    def reset_batch(self, engine: RelayEngine, index: np.ndarray) -> None:
        """Score the candidates from the current state of games ``index`` and plan the best."""
        if engine.n_agents != self.config.n_agents:
            raise ValueError(
                f"PlannerPolicy: engine has K={engine.n_agents}, policy K={self.config.n_agents}"
            )
        idx = np.atleast_1d(np.asarray(index, dtype=np.int64))
        if self._executor is None or self._executor.engine is not engine:
            self._executor = PlanExecutor(engine)
            self.choice = np.full(engine.n_envs, -1, dtype=np.int64)
            self.scored_V = np.full(engine.n_envs, np.nan)
        if idx.shape[0] == 0:
            return
        plans = None
        if self.noisy or len(self.cands) == 1:
            pick = np.zeros(idx.shape[0], dtype=np.int64)
            self.scored_V[idx] = np.nan
        else:
            plans = plans_by_hop(engine, idx, self.cands)  # shared by scoring and live play
            V, success = score_candidates(engine, idx, self.cands, plans)
            V = np.where(success, V, -np.inf)
            pick = np.argmax(V, axis=0)  # first of the best: the baseline on ties
            self.scored_V[idx] = V[pick, np.arange(idx.shape[0])]
        self.choice[idx] = pick
        for c, cand in enumerate(self.cands):
            sel = np.flatnonzero(pick == c)
            plan = None if plans is None else subset_plan(plans[cand.params.hop_range], sel)
            configure(self._executor, idx[sel], cand, engine.budget[idx[sel]], plan)

    def act_batch(self, engine: RelayEngine) -> np.ndarray:
        """(n, K, action_dim) actions in [-1, 1] for the current state of every game."""
        if self._executor is None or self._executor.engine is not engine:
            self.reset_batch(engine, np.arange(engine.n_envs))
        assert self._executor is not None
        dp, dphi = self._executor.actions()
        return encode_actions(self.config, dp, dphi)
