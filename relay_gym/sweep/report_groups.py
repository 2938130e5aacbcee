"""The report's groups (:class:`Group`: one algorithm, scenario, cell K and evaluated K over
the finished seeds) and their statistics (``report.csv``; :func:`summarize`)."""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from relay_gym.evaluation.results import played_agents, policy_rows, read_results
from relay_gym.evaluation.stats import (
    BOOTSTRAP_SEED,
    N_RESAMPLES,
    RUN_STATE_STATISTICS,
    r_bins,
    runs_states_summary,
)
from relay_gym.models.run_folder import read_status
from relay_gym.sweep.report_cells import cell_states, load_plan, plan_cells, run_recipe
from relay_gym.sweep.settings_check import FROM_SCRATCH

#: report.csv's columns: a group's key (the cell's K, the K played, the K trained on, whether K
#: is zero-shot), its counts, the baseline's mean V, and each statistic with its interval.
REPORT_COLUMNS = ["algorithm", "scenario", "cell_K", "K", "trained_K", "zero_shot", "n_seeds",
                  "n_states", "V_base"] + [
    f"{name}{suffix}" for name in RUN_STATE_STATISTICS for suffix in ("", "_lo", "_hi")
] + ["recipe", "played"]  # fmt: skip
BASELINE = "baseline"


@dataclass
class Group:
    """The evaluations of one (algorithm, scenario, cell K, evaluated K): seeds x common
    states."""

    name: str
    scenario: str
    K: int
    """The evaluated K."""
    cell_K: int
    """The K of the cells' folder (relay-train's ``--agents``)."""
    trained_K: tuple[int, ...]
    """The K the cells' models were trained on (:func:`trained_agents`, over the seeds)."""
    seeds: list[int]
    runs: list[Path]
    idx: np.ndarray  # (N,)
    R: np.ndarray  # (N,)
    V: np.ndarray  # (S, N)
    success: np.ndarray  # (S, N)
    V_base: np.ndarray  # (N,)
    recipe: str = FROM_SCRATCH
    """How the seeds' models started (:func:`run_recipe`; several joined by ``; ``)."""
    played: str = "final"
    """Which model of each run the evaluation played (the grid entry's ``play``)."""


def trained_agents(run: Path, cell_K: int) -> tuple[int, ...]:
    """The K a cell's model was trained on: the keys of ``status.json``'s ``frames_per_k``
    (the set trainer's game steps per stage K), else the cell's K."""
    frames = read_status(run).get("frames_per_k")
    if isinstance(frames, dict) and frames:
        return tuple(sorted(int(k) for k in frames))
    return (cell_K,)


def _cell_groups(name: str, scenario: str, cell_K: int, runs: list[tuple[int, Path]],
                 played: str = "final") -> list[Group]:  # fmt: skip
    """The groups of the finished seeds ``runs`` ((seed, run folder)) of one cell
    ``<name>/<scenario>/<K>``, one per evaluated K (``played``: the model of each run)."""
    per_k: dict[int, tuple[list[int], list[Path], list[dict], dict]] = {}
    trained: set[int] = set()
    recipes: dict[str, None] = {}
    for seed, run in runs:
        table = read_results(run / "eval" / "results.csv")
        label = f"{name}/{scenario}/{cell_K}/{seed}"
        trained.update(trained_agents(run, cell_K))
        recipes[run_recipe(run)] = None
        for K in played_agents(table, scenario, label):
            seeds, runs_k, per_seed, base = per_k.setdefault(K, ([], [], [], {}))
            seeds.append(seed)
            runs_k.append(run)
            per_seed.append(policy_rows(table, scenario, K, label))
            if not base:
                base.update(policy_rows(table, scenario, K, BASELINE))
    groups = []
    for K, (seeds, runs_k, per_seed, base) in sorted(per_k.items()):
        common = set(base)
        for rows in per_seed:
            common &= set(rows)
        idx = np.array(sorted(common), dtype=np.int64)
        if idx.size == 0:
            continue
        groups.append(Group(
            name=name, scenario=scenario, K=K, cell_K=cell_K, trained_K=tuple(sorted(trained)),
            seeds=seeds, runs=runs_k, idx=idx,
            R=np.array([base[i][0] for i in idx]),
            V=np.array([[rows[i][1] for i in idx] for rows in per_seed]),
            success=np.array([[rows[i][2] for i in idx] for rows in per_seed], float),
            V_base=np.array([base[i][1] for i in idx]),
            recipe="; ".join(recipes) or FROM_SCRATCH, played=played,
        ))  # fmt: skip
    return groups


def collect(
    out: str | os.PathLike, plan: dict | None = None, sweep_running: bool = False
) -> tuple[list[Group], list[dict]]:
    """The groups of the finished cells of the grid (``plan``, default: :func:`load_plan`) in
    the tree ``out``, and :func:`cell_states` of every cell."""
    plan = load_plan(out) if plan is None else plan
    cells = plan_cells(out, plan)
    states = cell_states(cells, sweep_running)
    finished: dict[tuple[str, str, int, str], list[tuple[int, Path]]] = {}
    for cell, row in zip(cells, states, strict=True):
        if row["state"] == "finished":
            finished.setdefault((cell.name, cell.scenario, cell.agents, cell.play), []).append(
                (cell.seed, cell.run_dir)
            )
    groups = []
    for (name, scenario, cell_K, played), runs in finished.items():
        groups += _cell_groups(name, scenario, cell_K, runs, played)
    return groups, states


def summarize(
    groups: list[Group], n_resamples: int = N_RESAMPLES, seed: int = BOOTSTRAP_SEED
) -> list[dict]:
    """One row per group, columns :data:`REPORT_COLUMNS` (every group seeded alike)."""
    rows = []
    for g in groups:
        s = runs_states_summary(g.V, g.success, g.V_base, r_bins(g.R, g.K), n_resamples,
                                seed=seed)  # fmt: skip
        row = {"algorithm": g.name, "scenario": g.scenario, "cell_K": g.cell_K, "K": g.K,
               "trained_K": " ".join(map(str, g.trained_K)),
               "zero_shot": "no" if g.K in g.trained_K else "yes",
               "n_seeds": s.pop("n_runs"), "recipe": g.recipe, "played": g.played,
               **s}  # fmt: skip
        rows.append({c: row[c] for c in REPORT_COLUMNS})
    return rows


def write_csv(path: Path, rows: list[dict]) -> None:
    """``rows`` as a CSV with :data:`REPORT_COLUMNS` (floats in ``repr``)."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=REPORT_COLUMNS)
        w.writeheader()
        for row in rows:
            w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
