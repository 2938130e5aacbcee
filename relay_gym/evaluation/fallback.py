"""Baseline fallback: the baseline takes over where a policy would fail (paper, "Results":
"because the system is deterministic, success or failure can be determined at any time; if a
state leads to failure, the baseline, which guarantees delivery on time, can be used").

:func:`fallback_rollout` plays the policy from every state (one batched engine), recording
``engine.snapshot()`` before every step (snapshot s: the state after s steps). States where it
delivers keep their episode (takeover step -1). Where it fails, a *takeover at step s* restores
snapshot s (the policy's steps 0..s-1 and their costs and path kept) and lets a fresh
``BaselinePolicy(config)`` plan from there (``reset_batch``: holders count as retrieved) and play
to the end, within the same T_max; the fallback episode is the takeover at the *last* step s that
still delivers, with the combined episode's metrics as the engine counts them.

Takeover at s = 0 is the baseline alone, which delivers everywhere (its guarantee); s = T_max
fails. ``search="bisect"`` (default) bisects [0, T_max] per state, all failing states batched in
one engine per round (about log2(T_max) rollouts), keeping a delivering takeover at lo and a
failing one at hi: the step returned is verified to deliver and the next verified to fail, but if
success is not monotone in s it is *a* such step, not necessarily the last. ``search="scan"``
tries every s from T_max - 1 down and returns the last exactly, at about T_max / log2(T_max)
times the cost. A state where even s = 0 fails keeps the policy's episode and step -1. The game
must be deterministic (no transition noise), else the replay is not the game.

``make_baseline`` (``fallback_rows``' ``fallback``, ``relay-eval --fallback NAME``) takes any
policy that plans from a mid-game state instead of the baseline, e.g. the planner
(:mod:`relay_gym.planner`), which scores its candidates, the baseline among them, from the
snapshot, so it delivers from every snapshot the baseline delivers from.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import METRIC_NAMES, RelayEngine
from relay_gym.core.initial_states import InitialStates
from relay_gym.core.policy import BatchPolicy
from relay_gym.core.rollout import play

SEARCHES = ("bisect", "scan")
#: When the baseline takes over a failing state: at the last step that still delivers (the
#: issue's rule), or at the start (the baseline's own episode: the policy is not used at all).
TAKEOVERS = ("last", "start")
#: Label of a policy with the baseline fallback in results tables: "<policy>+fallback".
FALLBACK_SUFFIX = "+fallback"


def fallback_name(policy_name: str) -> str:
    """The label of ``policy_name`` played with the baseline fallback."""
    return policy_name + FALLBACK_SUFFIX


@dataclass(frozen=True)
class FallbackResult:
    """Per state (arrays of length n): the combined episodes' ``metrics`` (as ``rollout``
    returns them), the policy's own ``own_metrics``, ``takeover_step`` (the step from which the
    baseline played; -1 where the policy's own episode is kept) and ``n_replays`` (baseline
    rollouts run, for information)."""

    metrics: dict[str, np.ndarray]
    own_metrics: dict[str, np.ndarray]
    takeover_step: np.ndarray  # (n,) int64
    n_replays: int

    @property
    def rescued(self) -> np.ndarray:
        """(n,) bool: states the policy alone fails and the fallback delivers."""
        return self.takeover_step >= 0


def _default_baseline(config: RelayConfig) -> BatchPolicy:
    from relay_gym.evaluation.policies import make_policy

    return make_policy("baseline", config)


def play_recorded(
    policy: BatchPolicy, config: RelayConfig, states: InitialStates
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Play ``policy`` from ``states``; (metrics, history) with history[field] shaped
    (steps + 1, n, ...): the engine's snapshot before each step and after the last."""
    engine = RelayEngine(config, len(states))
    engine.reset(states)
    snapshots: list[dict[str, np.ndarray]] = []
    play(policy, engine, observe=lambda e: snapshots.append(e.snapshot()))
    history = {f: np.stack([s[f] for s in snapshots]) for f in snapshots[0]}
    return engine.episode_metrics(), history


def takeover(
    config: RelayConfig,
    history: dict[str, np.ndarray],
    games: np.ndarray,
    steps: np.ndarray,
    make_baseline: Callable[[RelayConfig], BatchPolicy] = _default_baseline,
) -> dict[str, np.ndarray]:
    """Metrics of the episodes of ``games`` (m,) taken over by the baseline at ``steps`` (m,)
    (snapshot ``steps[i]`` of game ``games[i]``, then the baseline to the end)."""
    m = games.shape[0]
    engine = RelayEngine(config, m)
    last = next(iter(history.values())).shape[0] - 1
    engine.restore({f: a[np.minimum(steps, last), games] for f, a in history.items()})
    play(make_baseline(config), engine)
    return engine.episode_metrics()


def fallback_rollout(
    policy: BatchPolicy,
    config: RelayConfig,
    states: InitialStates,
    search: str = "bisect",
    make_baseline: Callable[[RelayConfig], BatchPolicy] = _default_baseline,
    when: str = "last",
) -> FallbackResult:
    """Play ``policy`` from ``states`` with the baseline taking over where it fails (see the
    module docstring). ``make_baseline(config)`` makes the fallback policy (default: the
    baseline). ``when="start"`` replaces a failing episode by the baseline's own from step 0
    instead of searching the last delivering step (the other reading of the paper's remark:
    failure is known before the game starts)."""
    if search not in SEARCHES:
        raise ValueError(f"search: got {search!r}; allowed: 'bisect' or 'scan'")
    if when not in TAKEOVERS:
        raise ValueError(f"when: got {when!r}; allowed: 'last' or 'start'")
    if config.noise_pos > 0 or config.noise_phi > 0:
        raise ValueError(
            "fallback: the game has transition noise (noise_pos="
            f"{config.noise_pos}, noise_phi={config.noise_phi}); the fallback replays a "
            "deterministic game, so both must be 0"
        )
    if len(states) == 0:
        raise ValueError("fallback: states is empty")
    own, history = play_recorded(policy, config, states)
    metrics = {k: v.copy() for k, v in own.items()}
    n = len(states)
    step = np.full(n, -1, dtype=np.int64)
    failed = np.flatnonzero(~own["success"])
    result = FallbackResult(metrics, own, step, 0)
    if failed.shape[0] == 0:
        return result
    t_max = config.max_steps
    replays = 0

    def record(games: np.ndarray, steps: np.ndarray, got: dict[str, np.ndarray]) -> None:
        for k in METRIC_NAMES:
            metrics[k][games] = got[k]
        step[games] = steps

    if search == "scan" and when == "last":
        todo = failed
        for s in range(t_max - 1, -1, -1):
            if todo.shape[0] == 0:
                break
            got = takeover(config, history, todo, np.full(todo.shape[0], s), make_baseline)
            replays += 1
            ok = got["success"]
            record(todo[ok], np.full(int(ok.sum()), s), {k: v[ok] for k, v in got.items()})
            todo = todo[~ok]
        return FallbackResult(metrics, own, step, replays)

    # takeover at 0 (the baseline alone); then bisection: lo delivers, hi fails
    got = takeover(
        config, history, failed, np.zeros(failed.shape[0], dtype=np.int64), make_baseline
    )
    replays += 1
    ok = got["success"]
    games = failed[ok]
    record(games, np.zeros(games.shape[0], dtype=np.int64), {k: v[ok] for k, v in got.items()})
    if when == "start":
        return FallbackResult(metrics, own, step, replays)
    lo = np.zeros(games.shape[0], dtype=np.int64)
    hi = np.full(games.shape[0], t_max, dtype=np.int64)
    while True:
        open_ = np.flatnonzero(hi - lo > 1)
        if open_.shape[0] == 0:
            break
        mid = (lo[open_] + hi[open_]) // 2
        got = takeover(config, history, games[open_], mid, make_baseline)
        replays += 1
        ok = got["success"]
        record(games[open_[ok]], mid[ok], {k: v[ok] for k, v in got.items()})
        lo[open_[ok]] = mid[ok]
        hi[open_[~ok]] = mid[~ok]
    return FallbackResult(metrics, own, step, replays)


def fallback_rows(
    label: str,
    policy: BatchPolicy,
    config: RelayConfig,
    idx: np.ndarray,
    states: InitialStates,
    fallback: str = "baseline",
) -> list[tuple[tuple[str, int, str, int], str]]:
    """Results-file rows of a chunk played with the fallback: the policy's own episodes under
    ``label`` and the fallback episodes under ``fallback_name(label)`` (same format as
    ``relay_gym.evaluation.results.format_rows``, which writes them). ``fallback`` names the
    registered policy that takes over (``relay_gym.evaluation.policies``; it must deliver from
    any mid-game state, as the baseline and the planner do)."""
    from relay_gym.evaluation.policies import make_policy
    from relay_gym.evaluation.results import format_rows

    r = fallback_rollout(policy, config, states, make_baseline=lambda c: make_policy(fallback, c))
    K, scenario = config.n_agents, config.scenario
    return format_rows(scenario, K, label, idx, states.R, r.own_metrics) + format_rows(
        scenario, K, fallback_name(label), idx, states.R, r.metrics
    )
