"""Per-state results paired with the baseline, and their summary per (scenario, K, policy): the
tables relay-eval writes (``results_paired.csv``, ``summary.csv``), with the estimators and
bootstrap intervals of :mod:`relay_gym.evaluation.stats`."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from relay_gym.evaluation.stats import (
    BOOTSTRAP_SEED,
    N_RESAMPLES,
    describe,
    paired_difference,
    r_bins,
    win_share,
)

# ---------------------------------------------------------------------- results tables
#: Columns a per-state results table gains when paired with the baseline: the baseline's figures
#: for the same (scenario, K, idx) and the differences policy - baseline (NaN without a baseline
#: row for that state).
PAIRED_EXTRA_COLUMNS = (
    "success_base", "V_base", "T_del_base", "D_tot_base", "dV", "dT_del", "dD_tot",
)  # fmt: skip

#: The metrics summarised per group; T_del over the delivered states only.
SUMMARY_METRICS = ("V", "T_del", "D_tot")


def pair_with_baseline(
    results: dict[str, np.ndarray], baseline: str = "baseline"
) -> dict[str, np.ndarray]:
    """``results`` (columns as ``relay_gym.evaluation.results.read_results`` returns them) with
    :data:`PAIRED_EXTRA_COLUMNS` added, matched on (scenario, K, idx).

    ``success_base`` is 1.0 / 0.0 (NaN when unmatched); ``dT_del`` uses T_del as written
    (T_max for a failed episode). The baseline's own rows get differences 0.
    """
    is_base = results["policy"] == baseline
    n = results["idx"].shape[0]
    keys = list(zip(np.asarray(results["scenario"]).tolist(), np.asarray(results["K"]).tolist(),
                    np.asarray(results["idx"]).tolist(), strict=True))  # fmt: skip
    lookup = {key: j for j, key in enumerate(keys) if is_base[j]}
    # (n,) row of the baseline's result for the same state, -1 if none
    match = np.array([lookup.get(key, -1) for key in keys], dtype=np.int64).reshape(n)
    found = match >= 0
    out = dict(results)
    for col, src in (("success_base", "success"), ("V_base", "V"), ("T_del_base", "T_del"),
                     ("D_tot_base", "D_tot")):  # fmt: skip
        base = np.full(n, np.nan)
        base[found] = results[src][match[found]].astype(np.float64)
        out[col] = base
    out["dV"] = results["V"] - out["V_base"]
    out["dT_del"] = results["T_del"] - out["T_del_base"]
    out["dD_tot"] = results["D_tot"] - out["D_tot_base"]
    return out


def summary_columns(statistics: Sequence[str] = ("mean", "median", "iqm")) -> list[str]:
    """Column names of :func:`summarize_paired`'s rows, in order (``recipe``, how a model was
    trained, is added by relay-eval from its metadata; empty for other policies)."""
    cols = ["scenario", "K", "policy", "recipe", "n", "success_rate", "success_rate_lo",
            "success_rate_hi"]  # fmt: skip
    for m in SUMMARY_METRICS:
        for s in statistics:
            cols += [f"{m}_{s}", f"{m}_{s}_lo", f"{m}_{s}_hi"]
    for m in SUMMARY_METRICS:
        cols += [f"d{m}_mean", f"d{m}_mean_lo", f"d{m}_mean_hi"]
    return cols + ["n_paired", "win_share", "tie_share"]


def summarize_paired(
    results: dict[str, np.ndarray],
    groups: Sequence[tuple[str, int, str, np.ndarray]],
    baseline: str = "baseline",
    n_resamples: int = N_RESAMPLES,
    confidence: float = 0.95,
    seed: int = BOOTSTRAP_SEED,
    n_bins: int = 4,
    r_com: float = 1.0,
) -> list[dict]:
    """One row per group (scenario, K, policy, idx of the states asked for), columns
    :func:`summary_columns`.

    Per group: success rate; mean, median and IQM of V (all states), T_del (delivered states)
    and D_tot (all states), each with its interval; the mean paired difference policy - baseline
    of V and D_tot over the states the baseline was played on, and of T_del over the states
    both delivered; the win and tie shares of V. Strata: :func:`r_bins` of R (``n_bins`` per K).
    Intervals are seeded per group and column with ``seed``, so a row does not depend on which
    other groups are summarised, and a group's states are taken in the order of their idx, so
    it does not depend on the order of the rows in ``results`` either.
    """
    paired = pair_with_baseline(results, baseline)
    rows = []
    for scenario, K, policy, idx in groups:
        mask = (paired["scenario"] == scenario) & (paired["K"] == K)
        mask &= (paired["policy"] == policy) & np.isin(paired["idx"], idx)
        rows_of = np.flatnonzero(mask)
        rows_of = rows_of[np.argsort(paired["idx"][rows_of], kind="stable")]  # by idx: the
        g = {c: v[rows_of] for c, v in paired.items()}  # resamples do not depend on row order
        strata = r_bins(g["R"], K, n_bins, r_com)
        ok = g["success"]
        row: dict = {"scenario": scenario, "K": int(K), "policy": policy, "n": int(mask.sum())}
        s = describe(ok.astype(np.float64), strata, ("mean",), n_resamples, confidence, seed)
        row.update(success_rate=s["mean"], success_rate_lo=s["mean_lo"],
                   success_rate_hi=s["mean_hi"])  # fmt: skip
        for m in SUMMARY_METRICS:
            sel = ok if m == "T_del" else np.ones_like(ok)
            d = describe(g[m][sel], strata[sel], ("mean", "median", "iqm"), n_resamples,
                         confidence, seed)  # fmt: skip
            row.update({f"{m}_{k}": v for k, v in d.items()})
        has_base = ~np.isnan(g["V_base"])
        for m in SUMMARY_METRICS:
            sel = has_base & (ok & (g["success_base"] == 1.0) if m == "T_del" else has_base)
            p = paired_difference(g[m][sel], g[f"{m}_base"][sel], strata[sel], n_resamples,
                                  confidence, seed)  # fmt: skip
            row.update({f"d{m}_mean": p["diff"], f"d{m}_mean_lo": p["diff_lo"],
                        f"d{m}_mean_hi": p["diff_hi"]})  # fmt: skip
        row["n_paired"] = int(has_base.sum())
        row.update(win_share(g["V"][has_base], g["V_base"][has_base]))
        rows.append(row)
    return rows


def write_paired_csv(
    path: str | os.PathLike, paired: dict[str, np.ndarray], recipes: dict[str, str] | None = None
) -> None:
    """Write :func:`pair_with_baseline`'s columns as a CSV: the results columns, then
    :data:`PAIRED_EXTRA_COLUMNS` (floats in ``repr``, NaN as ``nan``), then with ``recipes``
    (label -> how the model was trained) a ``recipe`` column ("" for a label it lacks)."""
    from relay_gym.evaluation.results import RESULT_COLUMNS

    columns = list(RESULT_COLUMNS) + list(PAIRED_EXTRA_COLUMNS)
    if recipes is not None:
        columns.append("recipe")
    n = paired["idx"].shape[0]

    def cell(c: str, j: int) -> str:
        if c == "recipe":
            return recipes.get(str(paired["policy"][j]), "")
        v = paired[c][j]
        if c == "success":
            return str(int(v))
        if isinstance(v, (float, np.floating)):
            return repr(float(v))
        return str(v)

    with open(path, "w") as fh:
        fh.write(",".join(columns) + "\n")
        for j in range(n):
            fh.write(",".join(cell(c, j) for c in columns) + "\n")
