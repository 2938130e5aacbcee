"""Scoring candidate controllers exactly: play each one from the current state in a scratch
engine and read the executed V (SPEC.md, "Reward and value").

All candidates and all games are played in one batched :class:`RelayEngine` of m x C games
(candidate-major: game ``c * m + i`` is candidate c from state i), copied from the real engine's
snapshot, so a game taken over mid-episode (holders set, costs already paid, t > 0) is scored
from exactly where it is, within the same T_max. Actions go through the same encoding and
:class:`~relay_gym.core.actions.ActionDecoder` as the live game, so the live episode of the
chosen candidate repeats its scored one step for step (the game is deterministic). Games that
have ended are dropped from the scratch engine as they accumulate (the rest play on in a smaller
engine, with their executor state), so a batch costs about its mean episode length, not its
longest.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from relay_gym.baseline.executor import PlanExecutor
from relay_gym.baseline.planner import Plan, plan_games
from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.planner.candidates import Candidate

#: The scratch engine drops its ended games once at least this share of them has ended.
COMPACT_AT = 0.4


def encode_actions(config: RelayConfig, dp: np.ndarray, dphi: np.ndarray | None) -> np.ndarray:
    """(n, K, action_dim) continuous actions in [-1, 1] for displacements ``dp`` (n, K, 2) in
    R_com and antenna turns ``dphi`` (n, K) in radians (the baseline policy's encoding)."""
    out = np.empty(dp.shape[:2] + (config.action_dim,))
    out[..., :2] = dp / config.sigma_p
    if config.directional:
        out[..., 2] = (0.0 if dphi is None else dphi) / config.sigma_phi
    return np.clip(out, -1.0, 1.0)


def subset_plan(plan: Plan, index: np.ndarray) -> Plan:
    """The games ``index`` of ``plan``, in order."""
    return Plan(**{f.name: getattr(plan, f.name)[index] for f in fields(Plan)})


def plans_by_hop(engine: RelayEngine, index: np.ndarray, cands: list[Candidate]) -> dict:
    """hop range -> the baseline planner's :class:`Plan` of games ``index`` for that hop range
    (one planner call per hop range the candidates use: a plan does not depend on the rest)."""
    cfg = engine.config
    out: dict = {}
    for cand in cands:
        hop = cand.params.hop_range
        if hop not in out:
            out[hop] = plan_games(
                engine.pos[index], engine.R[index], engine.holds[index], cfg.r_com, hop
            )
    return out


def configure(
    executor: PlanExecutor,
    index: np.ndarray,
    candidate: Candidate,
    budget: np.ndarray,
    plan: Plan | None = None,
) -> None:
    """Give games ``index`` of ``executor`` the rules of ``candidate`` and their plan: ``plan``
    (one per game of ``index``, made for the candidate's hop range) or a fresh one."""
    if index.shape[0] == 0:
        return
    executor.set_params(index, candidate.params)
    speeds = candidate.speeds(executor.engine.config, budget)
    if speeds is not None:
        executor.speed[index] = speeds
    if plan is None:
        executor.plan(index)
    else:
        executor.assign(index, plan)


def score_candidates(
    engine: RelayEngine, index: np.ndarray, cands: list[Candidate], plans: dict | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Executed V and success of every candidate from the current state of games ``index``.

    ``plans``: the :func:`plans_by_hop` of these games (made here when None).

    Returns:
        V (C, m) and success (C, m) bool; V is -inf where a candidate does not apply to a game
        (:meth:`Candidate.applies`).
    """
    cfg = engine.config
    m, C = index.shape[0], len(cands)
    snap = engine.snapshot()
    budget = engine.budget[index]
    plays = np.stack([c.applies(cfg, budget) for c in cands])  # (C, m)
    rows = np.flatnonzero(plays.reshape(-1))  # candidate-major game numbers that are played
    games = index[rows % m]
    scratch = RelayEngine(cfg, rows.shape[0])
    scratch.restore({name: value[games] for name, value in snap.items()})
    executor = PlanExecutor(scratch)
    if plans is None:
        plans = plans_by_hop(engine, index, cands)
    which = rows // m
    for c, cand in enumerate(cands):
        sub = np.flatnonzero(which == c)
        plan = subset_plan(plans[cand.params.hop_range], rows[sub] % m)
        configure(executor, sub, cand, scratch.budget[sub], plan)
    decoder = ActionDecoder(cfg, "continuous", name="planner action")
    V = np.full(C * m, -np.inf)
    success = np.zeros(C * m, dtype=bool)
    while True:
        done = scratch.done
        if done.all() or done.mean() >= COMPACT_AT:
            got = scratch.episode_metrics(done)
            V[rows[done]] = got["V"]
            success[rows[done]] = got["success"]
            if done.all():
                break
            keep = np.flatnonzero(~done)  # drop the ended games: a smaller engine plays on
            rows = rows[keep]
            snap = scratch.snapshot()
            scratch = RelayEngine(cfg, keep.shape[0])
            scratch.restore({name: value[keep] for name, value in snap.items()})
            executor = executor.take(scratch, keep)
        dp, dphi = executor.actions()
        dp, dphi = decoder.decode(encode_actions(cfg, dp, dphi), scratch.n_envs)
        scratch.step(dp, dphi)
    return V.reshape(C, m), success.reshape(C, m)
