"""``relay-sweep report OUT``: the figures of a sweep per (algorithm, scenario, K), over seeds.

It reads every cell's evaluation (``OUT/<name>/<scenario>/<K>/<seed>/eval/results.csv``: the
cell's model under the label ``<name>/<scenario>/<K>/<seed>`` and the baseline, on the same
states), keeps the states every seed of a group and the baseline were played on, and summarises
each group with :func:`relay_gym.evaluation.stats.runs_states_summary` (success, V mean, IQM of
the seeds' mean V, V / baseline V, probability of improvement over the baseline, each with a
two-way stratified bootstrap interval over seeds and states; strata: the R-bins of
:func:`relay_gym.evaluation.stats.r_bins`). Cells without an evaluation are left out (and
counted).

A group is (algorithm, scenario, the cell's K, the evaluated K): a cell's model played at
several K (a grid's ``eval_agents``, for a team-size-invariant learner such as set-mappo) gives
a group per K its ``results.csv`` holds, every other cell one, at its own K. Each row says
which K the models were trained on (``trained_K``: the K of ``status.json``'s
``frames_per_k`` where the trainer records them, else the cell's K) and whether the evaluated K
is one of them (``zero_shot``: ``yes`` when it is not).

Written to ``OUT/report/`` (or ``--report-dir``): ``report.csv`` (one row per group, the columns
of :data:`REPORT_COLUMNS`), ``report.md`` (the same as a Markdown table), ``v_ratio_vs_K.png``
(V / baseline V against the evaluated K, one panel per scenario, a line and 95% band per
algorithm and trained K, filled markers at trained K, open ones at zero-shot K, and the paper's
MAPPO and MADDPG as black open squares and triangles, :mod:`relay_gym.sweep.reference`) and
``learning_curves.png`` (``eval/V_over_baseline`` of relay-train's periodic evaluation against
game steps: the mean over seeds and a 95% bootstrap band, one panel per scenario and cell K).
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
from relay_gym.sweep.reference import REFERENCE_LEARNERS, reference_ratios

#: report.csv's columns: a group's key (the cell's K, the K played, the K trained on, whether K
#: is zero-shot), its counts, the baseline's mean V, and each statistic with its interval.
REPORT_COLUMNS = ["algorithm", "scenario", "cell_K", "K", "trained_K", "zero_shot", "n_seeds",
                  "n_states", "V_base"] + [
    f"{name}{suffix}" for name in RUN_STATE_STATISTICS for suffix in ("", "_lo", "_hi")
]  # fmt: skip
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


def _cell_groups(name: str, scenario: str, cell_K: int, k_dir: Path) -> tuple[list[Group], int]:
    """The groups of one cell folder ``<name>/<scenario>/<K>`` (one per evaluated K) and the
    number of its seeds without an evaluation."""
    per_k: dict[int, tuple[list[int], list[Path], list[dict], dict]] = {}
    trained: set[int] = set()
    missing = 0
    for seed, run in _int_dirs(k_dir):
        results = run / "eval" / "results.csv"
        if not (run / "eval" / "summary.csv").is_file() or not results.is_file():
            missing += 1
            continue
        table = read_results(results)
        label = f"{name}/{scenario}/{cell_K}/{seed}"
        mine = (table["scenario"] == scenario) & (table["policy"] == label)
        evaluated = sorted({int(k) for k in table["K"][mine]})
        if not evaluated:
            missing += 1
            continue
        trained.update(trained_agents(run, cell_K))
        for K in evaluated:
            seeds, runs, per_seed, base = per_k.setdefault(K, ([], [], [], {}))
            seeds.append(seed)
            runs.append(run)
            per_seed.append(_rows(table, scenario, K, label))
            if not base:
                base.update(_rows(table, scenario, K, BASELINE))
    groups = []
    for K, (seeds, runs, per_seed, base) in sorted(per_k.items()):
        common = set(base)
        for rows in per_seed:
            common &= set(rows)
        idx = np.array(sorted(common), dtype=np.int64)
        if idx.size == 0:
            continue
        groups.append(Group(
            name=name, scenario=scenario, K=K, cell_K=cell_K, trained_K=tuple(sorted(trained)),
            seeds=seeds, runs=runs, idx=idx,
            R=np.array([base[i][0] for i in idx]),
            V=np.array([[rows[i][1] for i in idx] for rows in per_seed]),
            success=np.array([[rows[i][2] for i in idx] for rows in per_seed], float),
            V_base=np.array([base[i][1] for i in idx]),
        ))  # fmt: skip
    return groups, missing


def collect(out: str | os.PathLike) -> tuple[list[Group], int]:
    """The groups of the results tree ``out`` and the number of cells without an evaluation."""
    out = Path(out)
    groups, missing = [], 0
    for name_dir in sorted(p for p in out.iterdir() if p.is_dir() and p.name != "report"):
        for scenario in SCENARIOS:
            for cell_K, k_dir in _int_dirs(name_dir / scenario):
                found, lost = _cell_groups(name_dir.name, scenario, cell_K, k_dir)
                groups += found
                missing += lost
    return groups, missing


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
               "n_seeds": s.pop("n_runs"), **s}  # fmt: skip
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


def format_markdown(rows: list[dict], missing: int = 0) -> str:
    """The report table in Markdown, with what its columns mean."""
    lines = [
        "| algorithm | scenario | K | trained K | zero-shot | seeds | states | success % | "
        "V mean | V IQM (seeds) | baseline V | V / baseline V | P(V > baseline V) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['algorithm']} | {r['scenario']} | {r['K']} | {r['trained_K']} | "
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
        "trained K: the K the models were trained on; zero-shot: K is not one of them.",
    ]
    if missing:
        lines.append(f"{missing} cell(s) without a finished evaluation are not included.")
    return "\n".join(lines) + "\n"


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
) -> list[Path]:
    """Write the report of the results tree ``out`` (module docstring); returns its files.
    ``ValueError`` when ``out`` holds no finished evaluation."""
    out = Path(out)
    if not out.is_dir():
        raise ValueError(f"{str(out)!r} is not a folder (give a sweep's results tree)")
    groups, missing = collect(out)
    if not groups:
        raise ValueError(f"{str(out)!r} holds no finished evaluation of a sweep cell "
                         "(<name>/<scenario>/<K>/<seed>/eval/summary.csv)")  # fmt: skip
    rows = summarize(groups, n_resamples, seed)
    dest = Path(report_dir) if report_dir else out / "report"
    dest.mkdir(parents=True, exist_ok=True)
    written = [dest / "report.csv", dest / "report.md"]
    write_csv(written[0], rows)
    written[1].write_text(format_markdown(rows, missing))
    if figures:
        plot_ratio_vs_k(rows, dest / "v_ratio_vs_K.png")
        written.append(dest / "v_ratio_vs_K.png")
        if plot_learning_curves(groups, dest / "learning_curves.png", n_resamples, seed):
            written.append(dest / "learning_curves.png")
    return written
