"""Statistics of per-state results: point estimates, stratified bootstrap intervals, paired
comparisons with the baseline (numpy only, seeded).

What each figure estimates and what its interval covers: docs/explanation/statistics.md. In
short: ``iqm`` is rliable's interquartile mean (Agarwal et al. 2021): sorted value i of n stands
for the quantile interval [i / n, (i + 1) / n] and is weighted by its overlap with [0.25, 0.75],
divided by 0.5 (IQM of 1..8 = 4.5; of 1..5 = (0.15 * 2 + 0.2 * 3 + 0.15 * 4) / 0.5 = 3).
Intervals are percentile intervals of a stratified bootstrap (within every stratum, e.g. the
R-bins of :func:`r_bins`, as many states with replacement as it holds): the (1 - confidence) / 2
and (1 + confidence) / 2 quantiles over ``n_resamples`` (default 2,000) resamples from
``np.random.default_rng(seed)`` (default 0), so the same call gives the same interval; a sample
constant within each stratum has a zero-width one. A paired difference is ``policy - baseline``
per state, resampled by state so pairs stay together; a policy *beats* the baseline where its V
is strictly greater, and ties are reported apart (``tie_share``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

#: Resamples of the bootstrap when not given.
N_RESAMPLES = 2000
#: Seed of the bootstrap's generator when not given.
BOOTSTRAP_SEED = 0
#: Largest number of resampled values held in memory at once (resamples x states).
_BLOCK_VALUES = 2_000_000

Statistic = Callable[[np.ndarray], np.ndarray]


def _as_sample(values: object, name: str = "values") -> np.ndarray:
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError(f"{name}: got shape {x.shape}; expected a 1-d array")
    if not np.isfinite(x).all():
        raise ValueError(f"{name}: contains NaN or infinite values; must be finite")
    return x


def iqm_weights(n: int) -> np.ndarray:
    """(n,) weights of the sorted values in the interquartile mean (they sum to 1)."""
    if n < 1:
        raise ValueError(f"iqm_weights: n must be >= 1, got {n}")
    lo = np.arange(n) / n  # sorted value i covers [i/n, (i+1)/n]
    hi = (np.arange(n) + 1) / n
    overlap = np.clip(np.minimum(hi, 0.75) - np.maximum(lo, 0.25), 0.0, None)
    return overlap / 0.5


def iqm(values: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean along ``axis`` (fractional weights; see the module docstring)."""
    x = np.sort(np.asarray(values, dtype=np.float64), axis=axis)
    w = iqm_weights(x.shape[axis])
    return np.tensordot(np.moveaxis(x, axis, -1), w, axes=([-1], [0]))


def _mean(x: np.ndarray) -> np.ndarray:
    return x.mean(axis=-1)


def _median(x: np.ndarray) -> np.ndarray:
    return np.median(x, axis=-1)


def _iqm(x: np.ndarray) -> np.ndarray:
    return iqm(x, axis=-1)


#: name -> statistic over the last axis.
STATISTICS: dict[str, Statistic] = {"mean": _mean, "median": _median, "iqm": _iqm}


def _statistic(name: str) -> Statistic:
    if name not in STATISTICS:
        raise ValueError(f"statistic: got {name!r}; allowed: {', '.join(STATISTICS)}")
    return STATISTICS[name]


def _strata_index(strata: object, n: int) -> list[np.ndarray]:
    """The state indices of each stratum (one stratum of all n states if ``strata`` is None)."""
    if strata is None:
        return [np.arange(n)]
    s = np.asarray(strata)
    if s.shape != (n,):
        raise ValueError(f"strata: got shape {s.shape}; expected ({n},), one label per state")
    _, inverse = np.unique(s, return_inverse=True)
    return [np.flatnonzero(inverse == j) for j in range(inverse.max() + 1)]


def bootstrap_distribution(
    values: object,
    statistic: str | Statistic = "mean",
    strata: object = None,
    n_resamples: int = N_RESAMPLES,
    seed: int | np.random.Generator = BOOTSTRAP_SEED,
) -> np.ndarray:
    """(n_resamples,) values of ``statistic`` over stratified bootstrap resamples of ``values``.

    ``statistic`` is a name of :data:`STATISTICS` or a function reducing the last axis of a
    (B, n) array. ``strata`` (n,) labels the states' strata (None: one stratum). ``seed`` is an
    integer or a ``np.random.Generator``.
    """
    x = _as_sample(values)
    stat = _statistic(statistic) if isinstance(statistic, str) else statistic
    return _resampled(x, lambda block: stat(block)[:, None], 1, strata, n_resamples, seed)[:, 0]


def _check_resampling(confidence: float = 0.95, n_resamples: object = N_RESAMPLES) -> None:
    """``ValueError`` unless 0 < ``confidence`` < 1 and ``n_resamples`` is an integer >= 1."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence: got {confidence!r}; allowed: a number in (0, 1)")
    if isinstance(n_resamples, bool) or not isinstance(n_resamples, (int, np.integer)):
        raise ValueError(f"n_resamples: got {n_resamples!r}; allowed: an integer >= 1")
    if n_resamples < 1:
        raise ValueError(f"n_resamples: got {n_resamples}; allowed: an integer >= 1")


def _resampled(
    x: np.ndarray,
    statistics: Callable[[np.ndarray], np.ndarray],
    n_statistics: int,
    strata: object,
    n_resamples: int,
    seed: int | np.random.Generator,
) -> np.ndarray:
    """(n_resamples, n_statistics): ``statistics`` (a (b, n) -> (b, n_statistics) function) of
    stratified bootstrap resamples of ``x``, drawn in blocks from ``default_rng(seed)``."""
    n = x.shape[0]
    if n == 0:
        raise ValueError("bootstrap: values is empty")
    _check_resampling(n_resamples=n_resamples)
    groups = _strata_index(strata, n)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    out = np.empty((int(n_resamples), n_statistics))
    block = max(1, _BLOCK_VALUES // n)
    for start in range(0, int(n_resamples), block):
        b = min(block, int(n_resamples) - start)
        parts = [x[g[rng.integers(0, g.shape[0], size=(b, g.shape[0]))]] for g in groups]
        out[start : start + b] = statistics(np.concatenate(parts, axis=1))
    return out


def bootstrap_ci(
    values: object,
    statistic: str | Statistic = "mean",
    strata: object = None,
    n_resamples: int = N_RESAMPLES,
    confidence: float = 0.95,
    seed: int | np.random.Generator = BOOTSTRAP_SEED,
) -> tuple[float, float]:
    """Percentile ``confidence`` interval (low, high) of ``statistic`` by stratified bootstrap."""
    _check_resampling(confidence)
    dist = bootstrap_distribution(values, statistic, strata, n_resamples, seed)
    lo, hi = np.quantile(dist, [(1 - confidence) / 2, (1 + confidence) / 2])
    return float(lo), float(hi)


def _sorted_statistics(names: Sequence[str]) -> dict[str, Statistic]:
    """The named statistics as functions of a (B, n) array already sorted along its last axis
    (one sort serves the median and the IQM; the mean needs none)."""

    def median_of_sorted(s: np.ndarray) -> np.ndarray:
        n = s.shape[-1]
        return s[..., n // 2] if n % 2 else 0.5 * (s[..., n // 2 - 1] + s[..., n // 2])

    def iqm_of_sorted(s: np.ndarray) -> np.ndarray:
        return s @ iqm_weights(s.shape[-1])

    table = {"mean": _mean, "median": median_of_sorted, "iqm": iqm_of_sorted}
    for name in names:
        _statistic(name)  # a clear error for an unknown name
    return {name: table[name] for name in names}


def describe(
    values: object,
    strata: object = None,
    statistics: Sequence[str] = ("mean", "median", "iqm"),
    n_resamples: int = N_RESAMPLES,
    confidence: float = 0.95,
    seed: int = BOOTSTRAP_SEED,
) -> dict[str, float]:
    """``{stat: estimate, stat_lo: .., stat_hi: ..}`` for each statistic (NaN for no values).

    Every statistic's interval comes from the same resamples, those of ``default_rng(seed)``
    (exactly what :func:`bootstrap_ci` with that seed draws), so adding a statistic does not
    change the others' intervals; the resamples are drawn and sorted once for all of them.
    """
    x = _as_sample(values)
    row: dict[str, float] = {}
    if x.shape[0] == 0:
        for name in statistics:
            row[name] = row[f"{name}_lo"] = row[f"{name}_hi"] = math.nan
        return row
    _check_resampling(confidence)
    on_sorted = _sorted_statistics(statistics)
    needs_sort = any(name != "mean" for name in statistics)

    def all_statistics(block: np.ndarray) -> np.ndarray:  # (b, n) -> (b, n_statistics)
        ordered = np.sort(block, axis=-1) if needs_sort else block
        return np.stack([on_sorted[name](ordered) for name in statistics], axis=-1)

    dists = _resampled(x, all_statistics, len(statistics), strata, n_resamples, seed)
    ordered_x = np.sort(x)
    q = [(1 - confidence) / 2, (1 + confidence) / 2]
    for j, name in enumerate(statistics):
        row[name] = float(on_sorted[name](ordered_x))
        lo, hi = np.quantile(dists[:, j], q)
        row[f"{name}_lo"], row[f"{name}_hi"] = float(lo), float(hi)
    return row


def paired_difference(
    policy: object,
    baseline: object,
    strata: object = None,
    n_resamples: int = N_RESAMPLES,
    confidence: float = 0.95,
    seed: int = BOOTSTRAP_SEED,
) -> dict[str, float]:
    """Mean of ``policy - baseline`` per state and its interval: ``{diff, diff_lo, diff_hi}``."""
    a, b = _as_sample(policy, "policy"), _as_sample(baseline, "baseline")
    if a.shape != b.shape:
        raise ValueError(
            f"paired_difference: policy has {a.shape[0]} states, baseline {b.shape[0]}"
        )
    if a.shape[0] == 0:
        return {"diff": math.nan, "diff_lo": math.nan, "diff_hi": math.nan}
    d = a - b
    lo, hi = bootstrap_ci(d, "mean", strata, n_resamples, confidence, seed)
    return {"diff": float(d.mean()), "diff_lo": lo, "diff_hi": hi}


def win_share(policy: object, baseline: object) -> dict[str, float]:
    """``{win_share, tie_share}``: fractions of states with policy V > baseline V (strictly), and
    with equal V (ties do not count as wins)."""
    a, b = _as_sample(policy, "policy"), _as_sample(baseline, "baseline")
    if a.shape != b.shape:
        raise ValueError(f"win_share: policy has {a.shape[0]} states, baseline {b.shape[0]}")
    if a.shape[0] == 0:
        return {"win_share": math.nan, "tie_share": math.nan}
    return {"win_share": float(np.mean(a > b)), "tie_share": float(np.mean(a == b))}


def r_bins(R: object, n_agents: object, n_bins: int = 4, r_com: float = 1.0) -> np.ndarray:
    """(n,) integer stratum labels: K times ``n_bins`` plus the bin of R in [K, K + 4] R_com.

    With the default 4 bins of width 1 R_com, bin 0 holds the dense games (R in [K, K + 1]) and
    bins 1..3 the sparse ones. R outside [K, K + 4] goes to the first or last bin.
    """
    R = np.asarray(R, dtype=np.float64)
    K = np.broadcast_to(np.asarray(n_agents, dtype=np.int64), R.shape)
    b = np.floor((R / r_com - K) * n_bins / 4.0).astype(np.int64)
    return K * n_bins + np.clip(b, 0, n_bins - 1)


# ---------------------------------------------------------------------- runs x states
#: Keys of :func:`runs_states_summary`'s result that carry an interval (``key_lo``, ``key_hi``).
RUN_STATE_STATISTICS = ("success", "V_mean", "V_iqm", "V_ratio", "prob_improvement")


def _run_state_matrix(values: object, name: str) -> np.ndarray:
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 1:
        raise ValueError(f"{name}: got shape {x.shape}; expected (runs, states), both >= 1")
    if not np.isfinite(x).all():
        raise ValueError(f"{name}: contains NaN or infinite values; must be finite")
    return x


def runs_states_summary(
    V: object,
    success: object,
    V_base: object,
    strata: object = None,
    n_resamples: int = N_RESAMPLES,
    confidence: float = 0.95,
    seed: int = BOOTSTRAP_SEED,
) -> dict[str, float]:
    """Figures of several training runs (seeds) of one algorithm, each evaluated on the same
    states, against the baseline on those states, with two-way stratified bootstrap intervals.

    ``V`` and ``success`` are (S, N): run i's V and success (0/1) in state j; ``V_base`` (N,) the
    baseline's V; ``strata`` (N,) the states' strata (e.g. :func:`r_bins`; None: one).

    Point estimates: ``success`` and ``V_mean``, the means over all runs and states;
    ``V_iqm``, the interquartile mean over runs of each run's mean V (rliable's IQM of run
    scores); ``V_ratio`` = V_mean / mean baseline V; ``prob_improvement``, the probability that
    a run's V in a state beats the baseline's in that state, ties counting one half (the
    Mann-Whitney form of rliable's probability of improvement, paired by state).

    Intervals (``<key>_lo``, ``<key>_hi``): percentile intervals over ``n_resamples`` resamples
    that draw the runs with replacement and, independently, the states with replacement within
    each stratum (the same states for every run, as in the evaluation: a crossed design). With
    one run only the states vary; with states constant within each run only the runs do. The
    draws come from ``default_rng(seed)``: the same call gives the same intervals. ``V_ratio``
    is NaN when the baseline's mean V is 0 (its interval: over the resamples where it is not).
    """
    V = _run_state_matrix(V, "V")
    ok = _run_state_matrix(success, "success")
    S, N = V.shape
    if ok.shape != (S, N):
        raise ValueError(f"success: got shape {ok.shape}; expected {V.shape}, as V")
    base = _as_sample(V_base, "V_base")
    if base.shape != (N,):
        raise ValueError(f"V_base: got shape {base.shape}; expected ({N},), one per state")
    _check_resampling(confidence, n_resamples)
    better = (V > base).astype(np.float64) + 0.5 * (V == base)
    weights = iqm_weights(S)

    def estimates(run_V, run_ok, run_better, base_mean):  # (b, S) x3, (b,) -> (b, 5)
        mean_V = run_V.mean(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):  # a baseline mean of 0: no ratio
            ratio = np.where(base_mean != 0, mean_V / base_mean, np.nan)
        return np.stack([run_ok.mean(axis=1), mean_V, np.sort(run_V, axis=1) @ weights,
                         ratio, run_better.mean(axis=1)], axis=1)  # fmt: skip

    point = estimates(V.mean(axis=1)[None], ok.mean(axis=1)[None], better.mean(axis=1)[None],
                      np.array([base.mean()]))[0]  # fmt: skip
    groups = _strata_index(strata, N)
    rng = np.random.default_rng(seed)
    dists = np.empty((int(n_resamples), len(RUN_STATE_STATISTICS)))
    block = max(1, _BLOCK_VALUES // N)
    for start in range(0, int(n_resamples), block):
        b = min(block, int(n_resamples) - start)
        counts = np.zeros(b * N)
        for g in groups:  # states drawn within each stratum, as many as it holds
            draws = g[rng.integers(0, g.shape[0], size=(b, g.shape[0]))]
            counts += np.bincount((draws + N * np.arange(b)[:, None]).ravel(), minlength=b * N)
        w = counts.reshape(b, N) / N  # (b, N) weight of each state in each resample
        runs = rng.integers(0, S, size=(b, S))  # (b, S) the runs drawn

        run_means = [np.take_along_axis(w @ x.T, runs, axis=1) for x in (V, ok, better)]
        dists[start : start + b] = estimates(*run_means, w @ base)  # (b, S) runs' means x3
    q = [(1 - confidence) / 2, (1 + confidence) / 2]
    row: dict[str, float] = {"n_runs": S, "n_states": N, "V_base": float(base.mean())}
    for j, name in enumerate(RUN_STATE_STATISTICS):
        finite = dists[:, j][np.isfinite(dists[:, j])]
        lo, hi = np.quantile(finite, q) if finite.size else (math.nan, math.nan)
        row[name], row[f"{name}_lo"], row[f"{name}_hi"] = float(point[j]), float(lo), float(hi)
    return row
