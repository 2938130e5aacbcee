"""``relay-sweep report OUT``: the figures of a sweep per (algorithm, scenario, K), over seeds.

The report is a report of the grid: it reads the grid's cells from ``OUT/sweep.json``'s
``plan`` (written by the sweep before any cell starts; ``--grid GRID.yaml`` gives the grid file
instead) and states every cell (:func:`cell_states`): ``finished`` (its files pass every check
of :func:`relay_gym.sweep.cells.inspect`: the final model, exactly the grid's states, a summary
that agrees), ``failed`` (with the reason), ``running`` (a sweep holds the tree's lock),
``interrupted``, ``unfinished`` (with what is missing or wrong) or ``missing`` (never started).
Only finished cells enter the figures. When a cell is not finished or a sweep holds the lock,
the report is partial: ``report.md``'s first line says so and why, and ``relay-sweep report``
exits with status 1. ``cells.csv`` lists every cell (:data:`CELL_COLUMNS`), with the states
per seed its evaluation holds and its recipe (``from scratch`` or ``warm start: <expert>``, from
the run's config.yaml ``settings.warm_start``); ``report.md`` lists every cell that is not
finished. A row's algorithm is labelled with its recipe in ``report.md`` (``mappo (warm start:
planner)``) and ``report.csv`` has it as ``recipe``.

It reads every finished cell's evaluation (``OUT/<name>/<scenario>/<K>/<seed>/eval/results.csv``:
the cell's model under the label ``<name>/<scenario>/<K>/<seed>`` and the baseline, on the same
states) and summarises each group with :func:`relay_gym.evaluation.stats.runs_states_summary`
(success, V mean, IQM of the seeds' mean V, V / baseline V, probability of improvement over the
baseline, each with a two-way stratified bootstrap interval over seeds and states; strata: the
R-bins of :func:`relay_gym.evaluation.stats.r_bins`).

A group is (algorithm, scenario, the cell's K, the evaluated K): a cell's model played at
several K (a grid's ``eval_agents``, for a team-size-invariant learner such as set-mappo) gives
a group per K its ``results.csv`` holds, every other cell one, at its own K. Each row says
which K the models were trained on (``trained_K``: the K of ``status.json``'s
``frames_per_k`` where the trainer records them, else the cell's K) and whether the evaluated K
is one of them (``zero_shot``: ``yes`` when it is not).

Written to ``OUT/report/`` (or ``--report-dir``): ``report.csv`` (one row per group, the columns
of :data:`REPORT_COLUMNS`), ``cells.csv``, ``report.md`` (the same as a Markdown table),
``v_ratio_vs_K.png`` (V / baseline V against the evaluated K, one panel per scenario, a line and
95% band per algorithm and trained K, filled markers at trained K, open ones at zero-shot K,
and the paper's MAPPO and MADDPG as black open squares and triangles,
:mod:`relay_gym.sweep.reference`) and
``learning_curves.png`` (``eval/V_over_baseline`` of relay-train's periodic evaluation against
game steps: the mean over seeds and a 95% bootstrap band, one panel per scenario and cell K),
and the finished cells in the field's formats (:mod:`relay_gym.sweep.report_interop`):
``marl_eval.json``, ``scores.npz`` and, with ``plots``, rliable's figures.
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from relay_gym.core.config import SCENARIOS
from relay_gym.evaluation.results import read_results
from relay_gym.evaluation.stats import (
    BOOTSTRAP_SEED,
    N_RESAMPLES,
    RUN_STATE_STATISTICS,
    bootstrap_ci,
    r_bins,
    runs_states_summary,
)
from relay_gym.sweep.cells import Cell, inspect, read_record
from relay_gym.sweep.reference import REFERENCE_LEARNERS, reference_ratios
from relay_gym.sweep.settings_check import FROM_SCRATCH, labelled, recipe

#: report.csv's columns: a group's key (the cell's K, the K played, the K trained on, whether K
#: is zero-shot), its counts, the baseline's mean V, and each statistic with its interval.
REPORT_COLUMNS = ["algorithm", "scenario", "cell_K", "K", "trained_K", "zero_shot", "n_seeds",
                  "n_states", "V_base"] + [
    f"{name}{suffix}" for name in RUN_STATE_STATISTICS for suffix in ("", "_lo", "_hi")
] + ["recipe"]  # fmt: skip
#: cells.csv's columns: every cell of the grid, its state, why, and what its files hold.
CELL_COLUMNS = ["algorithm", "scenario", "K", "seed", "state", "reason", "n_states",
                "game_steps", "recipe"]  # fmt: skip
#: What :func:`cell_states` calls a cell.
CELL_STATES = ("finished", "failed", "running", "interrupted", "unfinished", "missing")
BASELINE = "baseline"
#: The learning curve's scalar (relay-train's periodic evaluation, paired with the baseline).
CURVE_TAG = "eval/V_over_baseline"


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


def _int_dirs(folder: Path) -> list[tuple[int, Path]]:
    out = []
    for p in folder.iterdir() if folder.is_dir() else []:
        if p.is_dir() and p.name.isdigit():
            out.append((int(p.name), p))
    return sorted(out)


def _rows(table: dict, scenario: str, K: int, policy: str) -> dict[int, tuple[float, float, int]]:
    sel = (table["scenario"] == scenario) & (table["K"] == K) & (table["policy"] == policy)
    return {int(i): (float(r), float(v), int(s)) for i, r, v, s in
            zip(table["idx"][sel], table["R"][sel], table["V"][sel], table["success"][sel],
                strict=True)}  # fmt: skip


def trained_agents(run: Path, cell_K: int) -> tuple[int, ...]:
    """The K a cell's model was trained on: the keys of ``status.json``'s ``frames_per_k``
    (the set trainer's game steps per stage K), else the cell's K."""
    try:
        frames = json.loads((run / "status.json").read_text()).get("frames_per_k")
    except (OSError, ValueError, AttributeError):
        frames = None
    if isinstance(frames, dict) and frames:
        return tuple(sorted(int(k) for k in frames))
    return (cell_K,)


def run_recipe(run: Path) -> str:
    """``from scratch`` or ``warm start: <expert>``: the ``warm_start`` of the run's resolved
    settings (config.yaml's ``settings``)."""
    import yaml

    try:
        doc = yaml.safe_load((run / "config.yaml").read_text())
        ws = doc["settings"].get("warm_start")
    except (OSError, ValueError, yaml.YAMLError, KeyError, TypeError, AttributeError):
        return FROM_SCRATCH
    return recipe(ws)


def _cell_groups(name: str, scenario: str, cell_K: int, runs: list[tuple[int, Path]]
                 ) -> list[Group]:  # fmt: skip
    """The groups of the finished seeds ``runs`` ((seed, run folder)) of one cell
    ``<name>/<scenario>/<K>``, one per evaluated K."""
    per_k: dict[int, tuple[list[int], list[Path], list[dict], dict]] = {}
    trained: set[int] = set()
    recipes: dict[str, None] = {}
    for seed, run in runs:
        table = read_results(run / "eval" / "results.csv")
        label = f"{name}/{scenario}/{cell_K}/{seed}"
        mine = (table["scenario"] == scenario) & (table["policy"] == label)
        trained.update(trained_agents(run, cell_K))
        recipes[run_recipe(run)] = None
        for K in sorted({int(k) for k in table["K"][mine]}):
            seeds, runs_k, per_seed, base = per_k.setdefault(K, ([], [], [], {}))
            seeds.append(seed)
            runs_k.append(run)
            per_seed.append(_rows(table, scenario, K, label))
            if not base:
                base.update(_rows(table, scenario, K, BASELINE))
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
            recipe="; ".join(recipes) or FROM_SCRATCH,
        ))  # fmt: skip
    return groups


def load_plan(out: str | os.PathLike, grid: str | os.PathLike | None = None) -> dict:
    """The grid's plan (:func:`relay_gym.sweep.run.grid_plan`): from the grid file ``grid``
    when given, else from ``OUT/sweep.json``; ``ValueError`` when there is neither."""
    from relay_gym.sweep.run import SWEEP_RECORD, grid_plan

    if grid is not None:
        from relay_gym.sweep.grid import load_grid

        return grid_plan(load_grid(grid))
    path = Path(out) / SWEEP_RECORD
    try:
        plan = json.loads(path.read_text())["plan"]
    except FileNotFoundError:
        raise ValueError(f"{str(out)!r} has no {SWEEP_RECORD} (the grid of its sweep); give "
                         "the grid file with --grid") from None  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError):
        raise ValueError(f"{str(path)!r} holds no grid plan (not written by this relay-sweep, "
                         "or damaged); give the grid file with --grid") from None  # fmt: skip
    return plan


def plan_cells(out: str | os.PathLike, plan: dict) -> list[Cell]:
    """Every cell of ``plan`` in the tree ``out`` (as :func:`relay_gym.sweep.cells.expand`)."""
    root = str(Path(out).resolve())
    ev = plan["eval"]
    return [Cell(out=root, name=a["name"], algo=a["algo"], scenario=s, agents=K, seed=seed,
                 steps=a["steps"], eval_n_states=ev["n_states"], eval_seed=ev["seed"],
                 eval_agents=tuple(a.get("eval_agents") or ()))
            for a in plan["algorithms"] for s in plan["scenarios"] for K in plan["agents"]
            for seed in plan["seeds"]]  # fmt: skip


def _last_error(record: dict) -> str:
    errors = record.get("errors") or []
    if not errors:
        return "failed (no error recorded)"
    last = errors[-1]
    tail = (last.get("tail") or "").strip().splitlines()
    return f"{last.get('phase')}, exit status {last.get('rc')}: {tail[-1] if tail else ''}"


def _n_states(cell: Cell) -> str:
    """The states per evaluated K the cell's results hold for its model (``K:n`` each)."""
    path = cell.eval_dir / "results.csv"
    if not path.is_file():
        return ""
    table = read_results(path)
    mine = table["policy"] == cell.rel
    ks = sorted({int(k) for k in table["K"][mine]})
    return " ".join(f"{K}:{int((mine & (table['K'] == K)).sum())}" for K in ks)


def _game_steps(cell: Cell) -> str:
    try:
        return str(json.loads((cell.run_dir / "status.json").read_text())["game_steps"])
    except (OSError, ValueError, KeyError, TypeError):
        return ""


def cell_states(cells: list[Cell], sweep_running: bool) -> list[dict]:
    """One row per cell (:data:`CELL_COLUMNS`): its state (:data:`CELL_STATES`, module
    docstring), the reason when it is not finished, what its files hold."""
    rows = []
    for cell in cells:
        found = inspect(cell)
        record = read_record(cell)
        kept = record.get("state")
        reason = found.reason
        if found.state == "finished":
            state, reason = "finished", ""
        elif found.state == "broken":
            state = "failed"
        elif kept == "running":
            state = "running" if sweep_running else "interrupted"
            if not sweep_running:
                reason = reason or "its sweep ended without finishing it (killed?)"
        elif kept == "failed":
            state, reason = "failed", _last_error(record)
        elif kept == "interrupted":
            state = "interrupted"
        elif found.state == "new" and not record:
            state, reason = "missing", "never started"
        else:
            state = "unfinished"
            reason = reason or f"not finished ({found.state})"
        rows.append({"algorithm": cell.name, "scenario": cell.scenario, "K": cell.agents,
                     "seed": cell.seed, "state": state, "reason": reason,
                     "n_states": _n_states(cell), "game_steps": _game_steps(cell),
                     "recipe": run_recipe(cell.run_dir)})  # fmt: skip
    return rows


def collect(
    out: str | os.PathLike, plan: dict | None = None, sweep_running: bool = False
) -> tuple[list[Group], list[dict]]:
    """The groups of the finished cells of the grid (``plan``, default: :func:`load_plan`) in
    the tree ``out``, and :func:`cell_states` of every cell."""
    plan = load_plan(out) if plan is None else plan
    cells = plan_cells(out, plan)
    states = cell_states(cells, sweep_running)
    finished: dict[tuple[str, str, int], list[tuple[int, Path]]] = {}
    for cell, row in zip(cells, states, strict=True):
        if row["state"] == "finished":
            finished.setdefault((cell.name, cell.scenario, cell.agents), []).append(
                (cell.seed, cell.run_dir)
            )
    groups = []
    for (name, scenario, cell_K), runs in finished.items():
        groups += _cell_groups(name, scenario, cell_K, runs)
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
               "n_seeds": s.pop("n_runs"), "recipe": g.recipe, **s}  # fmt: skip
        rows.append({c: row[c] for c in REPORT_COLUMNS})
    return rows


def write_csv(path: Path, rows: list[dict]) -> None:
    """``rows`` as a CSV with :data:`REPORT_COLUMNS` (floats in ``repr``)."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=REPORT_COLUMNS)
        w.writeheader()
        for row in rows:
            w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})


def _ci(row: dict, key: str, scale: float = 1.0, digits: int = 3) -> str:
    v, lo, hi = (row[key] * scale, row[f"{key}_lo"] * scale, row[f"{key}_hi"] * scale)
    return f"{v:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def status_line(states: list[dict], holder: str | None = None) -> str:
    """The report's first line: complete, or partial and why (counts of :data:`CELL_STATES`,
    the sweep holding the tree)."""
    counts = {s: sum(r["state"] == s for r in states) for s in CELL_STATES}
    n = len(states)
    if counts["finished"] == n and holder is None:
        return f"**Complete report**: all {n} cells of the grid finished."
    parts = ", ".join(f"{counts[s]} {s}" for s in CELL_STATES[1:])
    running = f"; {holder}" if holder else ""
    return (f"**Partial report**: {counts['finished']} of {n} cells of the grid finished "
            f"({parts}){running}. The rows below use the finished cells only.")  # fmt: skip


def _label(row: dict) -> str:
    return "; ".join(labelled(row["algorithm"], r) for r in row["recipe"].split("; "))


def format_markdown(rows: list[dict], states: list[dict] | None = None,
                    holder: str | None = None) -> str:  # fmt: skip
    """The report in Markdown: its status line, the table with what its columns mean, and
    every cell that is not finished (``states``: :func:`cell_states`)."""
    states = states or []
    lines = [
        status_line(states, holder),
        "",
        "| algorithm | scenario | K | trained K | zero-shot | seeds | states | success % | "
        "V mean | V IQM (seeds) | baseline V | V / baseline V | P(V > baseline V) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {_label(r)} | {r['scenario']} | {r['K']} | {r['trained_K']} | "
            f"{r['zero_shot']} | {r['n_seeds']} | "
            f"{r['n_states']} | {_ci(r, 'success', 100.0, 1)} | {_ci(r, 'V_mean')} | "
            f"{_ci(r, 'V_iqm')} | {r['V_base']:.3f} | {_ci(r, 'V_ratio')} | "
            f"{_ci(r, 'prob_improvement')} |"
        )
    lines += [
        "",
        "Estimates with 95% intervals of a stratified bootstrap over seeds and states (seeds "
        "and states drawn independently, states within their R-bin). V IQM: interquartile mean "
        "over seeds of each seed's mean V. P(V > baseline V): probability that a seed's V in a "
        "state beats the baseline's in the same state (ties count 1/2). K: the K played; "
        "trained K: the K the models were trained on; zero-shot: K is not one of them. "
        "states: per seed (every finished seed holds exactly the grid's states). An algorithm "
        "warm-started from an expert says so in brackets; cells.csv lists every cell.",
    ]
    steps: dict[tuple, set[str]] = {}
    for r in states:
        if r["state"] == "finished":
            steps.setdefault((r["algorithm"], r["scenario"], r["K"]), set()).add(r["game_steps"])
    uneven = {k: v for k, v in steps.items() if len(v) > 1}
    if uneven:
        lines += ["", "Seeds that trained different game steps (status.json):"]
        lines += [f"- {a} {s} K={k}: {', '.join(sorted(v, key=lambda x: int(x or 0)))}"
                  for (a, s, k), v in uneven.items()]  # fmt: skip
    others = [r for r in states if r["state"] != "finished"]
    if others:
        lines += [
            "",
            "Cells not in the table:",
            "",
            "| algorithm | scenario | K | seed | state | reason |",
            "|---|---|---|---|---|---|",
        ]
        lines += [f"| {r['algorithm']} | {r['scenario']} | {r['K']} | {r['seed']} | {r['state']} "
                  f"| {r['reason'].replace('|', '/')} |" for r in others]  # fmt: skip
    return "\n".join(lines) + "\n"


def write_cells_csv(path: Path, states: list[dict]) -> None:
    """:func:`cell_states` as a CSV with :data:`CELL_COLUMNS`."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CELL_COLUMNS)
        w.writeheader()
        w.writerows(states)


def _curve(run: Path) -> tuple[np.ndarray, np.ndarray] | None:
    try:
        from relay_gym.evaluation.learning_curves import read_curves

        curve = read_curves(run, (CURVE_TAG,))[CURVE_TAG]
    except (ValueError, OSError, ImportError, KeyError):
        return None
    return curve.steps, curve.values


def mean_curve(
    curves: list[tuple[np.ndarray, np.ndarray]], n_resamples: int = N_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """(steps, mean, lo, hi) over runs: each run interpolated onto the first run's steps within
    the range every run covers; the band is a bootstrap interval of the mean over runs."""
    lo_step = max(float(s[0]) for s, _ in curves)
    hi_step = min(float(s[-1]) for s, _ in curves)
    steps = curves[0][0]
    steps = steps[(steps >= lo_step) & (steps <= hi_step)]
    values = np.array([np.interp(steps, s, v) for s, v in curves])  # (S, n_steps)
    mean = values.mean(axis=0)
    bands = [bootstrap_ci(values[:, j], "mean", None, n_resamples, seed=seed)
             for j in range(steps.shape[0])]  # fmt: skip
    lo = np.array([b[0] for b in bands])
    hi = np.array([b[1] for b in bands])
    return steps, mean, lo, hi


def ratio_series(rows: list[dict], scenario: str) -> list[tuple[str, list[dict]]]:
    """The lines of :func:`plot_ratio_vs_k` in one scenario: (label, rows by K). An algorithm
    whose every row was played at its cell's K is one line over its cells; one whose cells were
    played at other K too (``eval_agents``) is a line per cell K, labelled with its trained K."""
    lines = []
    mine = [r for r in rows if r["scenario"] == scenario]
    for name in dict.fromkeys(r["algorithm"] for r in mine):
        sel = [r for r in mine if r["algorithm"] == name]
        if all(r["K"] == r["cell_K"] for r in sel):
            lines.append((name, sorted(sel, key=lambda r: r["K"])))
            continue
        for cell_K in sorted({r["cell_K"] for r in sel}):
            part = sorted((r for r in sel if r["cell_K"] == cell_K), key=lambda r: r["K"])
            lines.append((f"{name} (trained K {part[0]['trained_K']})", part))
    return lines


def plot_ratio_vs_k(rows: list[dict], path: Path) -> None:
    """V / baseline V against K: a panel per scenario, a line and band per
    :func:`ratio_series` (filled markers at trained K, open ones at zero-shot K), paper
    points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenarios = [s for s in SCENARIOS if any(r["scenario"] == s for r in rows)]
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4.2 * len(scenarios), 3.6),
                             squeeze=False, sharey=True)  # fmt: skip
    for ax, scenario in zip(axes[0], scenarios, strict=True):
        for label, sel in ratio_series(rows, scenario):
            K = [r["K"] for r in sel]
            line = ax.plot(K, [r["V_ratio"] for r in sel], label=label)[0]
            color = line.get_color()
            ax.fill_between(K, [r["V_ratio_lo"] for r in sel], [r["V_ratio_hi"] for r in sel],
                            color=color, alpha=0.2, linewidth=0)  # fmt: skip
            for zero_shot in (False, True):
                pts = [r for r in sel if (r["zero_shot"] == "yes") == zero_shot]
                if pts:
                    ax.scatter([r["K"] for r in pts], [r["V_ratio"] for r in pts], marker="o",
                               facecolors="white" if zero_shot else color, edgecolors=color,
                               zorder=3)  # fmt: skip
        for learner, marker in zip(REFERENCE_LEARNERS, ("s", "^"), strict=True):
            pts = reference_ratios(learner, scenario)
            if pts:
                ax.scatter([k for k, _ in pts], [v for _, v in pts], marker=marker,
                           facecolors="none", edgecolors="k", label=f"paper {learner}")  # fmt: skip
        if any(r["scenario"] == scenario and r["zero_shot"] == "yes" for r in rows):
            ax.scatter([], [], marker="o", facecolors="white", edgecolors="grey",
                       label="zero-shot K (open)")  # fmt: skip
        ax.axhline(1.0, color="grey", linewidth=0.8, linestyle=":")
        ax.set_title(scenario)
        ax.set_xlabel("K (drones)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("V / baseline V")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_learning_curves(
    groups: list[Group], path: Path, n_resamples: int = N_RESAMPLES, seed: int = BOOTSTRAP_SEED
) -> bool:
    """Learning curves over seeds, a panel per (scenario, K); False when no run logged any."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [g for g in groups if g.K == g.cell_K]  # a cell's curve once, at its own K
    panels = list(dict.fromkeys((g.scenario, g.K) for g in groups))
    data = []
    for g in groups:
        curves = [c for c in (_curve(run) for run in g.runs) if c is not None and len(c[0])]
        if curves:
            data.append((g, mean_curve(curves, n_resamples, seed), len(curves)))
    if not data:
        return False
    n = len(panels)
    cols = min(n, 3)
    fig, axes = plt.subplots(math.ceil(n / cols), cols, figsize=(4.2 * cols,
                             3.4 * math.ceil(n / cols)), squeeze=False)  # fmt: skip
    for ax, (scenario, K) in zip(axes.ravel(), panels, strict=False):
        for g, (steps, mean, lo, hi), n_runs in data:
            if (g.scenario, g.K) != (scenario, K):
                continue
            line = ax.plot(steps, mean, label=f"{g.name} ({n_runs} seeds)")[0]
            ax.fill_between(steps, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
        ax.set_title(f"{scenario}, K = {K}")
        ax.set_xlabel("game steps")
        ax.set_ylabel("held-out V / baseline V")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def write_report(
    out: str | os.PathLike,
    report_dir: str | os.PathLike | None = None,
    n_resamples: int = N_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
    figures: bool = True,
    grid: str | os.PathLike | None = None,
    plots: bool = False,
) -> tuple[list[Path], bool]:
    """Write the report of the grid (``grid``, default: ``OUT/sweep.json``'s plan) in the
    results tree ``out`` (module docstring); returns its files and whether it is complete.
    With ``plots`` also rliable's figures of the finished cells (``ImportError`` without
    rliable). ``ValueError`` when ``out`` is not a folder or the grid is not known."""
    from relay_gym.sweep.report_interop import write_interop
    from relay_gym.sweep.run import TreeLock

    out = Path(out)
    if not out.is_dir():
        raise ValueError(f"{str(out)!r} is not a folder (give a sweep's results tree)")
    plan = load_plan(out, grid)
    lock, holder = TreeLock(out), None
    try:
        lock.acquire()  # no sweep starts on the tree while it is being read
    except ValueError as exc:
        lock, holder = None, str(exc).split(";")[0]
    try:
        groups, states = collect(out, plan, sweep_running=holder is not None)
        rows = summarize(groups, n_resamples, seed)
        dest = Path(report_dir) if report_dir else out / "report"
        dest.mkdir(parents=True, exist_ok=True)
        written = [dest / "report.csv", dest / "report.md", dest / "cells.csv"]
        write_csv(written[0], rows)
        exported, not_exported = write_interop(groups, dest, plots, n_resamples)
        markdown = format_markdown(rows, states, holder)
        if not_exported:
            markdown += f"\nmarl_eval.json and scores.npz not written: {not_exported}.\n"
        written[1].write_text(markdown)
        write_cells_csv(written[2], states)
        written += exported
        if figures and rows:
            plot_ratio_vs_k(rows, dest / "v_ratio_vs_K.png")
            written.append(dest / "v_ratio_vs_K.png")
            if plot_learning_curves(groups, dest / "learning_curves.png", n_resamples, seed):
                written.append(dest / "learning_curves.png")
    finally:
        if lock is not None:
            lock.release()
    complete = holder is None and all(r["state"] == "finished" for r in states)
    return written, complete
