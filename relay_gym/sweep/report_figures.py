"""The report's figures: V / baseline V against K (:func:`plot_ratio_vs_k`) and the learning
curves over seeds (:func:`plot_learning_curves`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from relay_gym.core.config import SCENARIOS
from relay_gym.evaluation.paper_results import paper_ratios
from relay_gym.evaluation.stats import BOOTSTRAP_SEED, N_RESAMPLES, bootstrap_ci

if TYPE_CHECKING:
    from relay_gym.sweep.report_groups import Group

#: The learning curve's scalar (relay-train's periodic evaluation, paired with the baseline).
CURVE_TAG = "eval/V_over_baseline"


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


def series_colors(rows: list[dict], scenarios: list[str], cycle: list[str]) -> dict[str, str]:
    """One colour per line label of :func:`ratio_series` over all ``scenarios`` (the same
    learner has the same colour in every panel), taken from ``cycle`` in order of first use."""
    labels = dict.fromkeys(label for s in scenarios for label, _ in ratio_series(rows, s))
    return {label: cycle[i % len(cycle)] for i, label in enumerate(labels)}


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
    colors = series_colors(rows, scenarios, plt.rcParams["axes.prop_cycle"].by_key()["color"])
    for ax, scenario in zip(axes[0], scenarios, strict=True):
        for label, sel in ratio_series(rows, scenario):
            K = [r["K"] for r in sel]
            color = colors[label]
            ax.plot(K, [r["V_ratio"] for r in sel], label=label, color=color)
            ax.fill_between(K, [r["V_ratio_lo"] for r in sel], [r["V_ratio_hi"] for r in sel],
                            color=color, alpha=0.2, linewidth=0)  # fmt: skip
            for zero_shot in (False, True):
                pts = [r for r in sel if (r["zero_shot"] == "yes") == zero_shot]
                if pts:
                    ax.scatter([r["K"] for r in pts], [r["V_ratio"] for r in pts], marker="o",
                               facecolors="white" if zero_shot else color, edgecolors=color,
                               zorder=3)  # fmt: skip
        for learner, marker in (("MAPPO", "s"), ("MADDPG", "^")):
            pts = paper_ratios(learner, scenario)
            if pts:
                ax.scatter([k for k, _ in pts], [v for _, v in pts], marker=marker,
                           facecolors="none", edgecolors="k", label=f"paper {learner}")  # fmt: skip
        if any(r["scenario"] == scenario and r["zero_shot"] == "yes" for r in rows):
            ax.scatter([], [], marker="o", facecolors="white", edgecolors="grey",
                       label="zero-shot K (open)")  # fmt: skip
        ax.axhline(1.0, color="grey", linewidth=0.8, linestyle=":", label="the baseline (1.0)")
        ax.set_title(scenario)
        ax.set_xlabel("K (drones)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("V / baseline V")
    handles: dict[str, object] = {}  # every panel's lines, once each, in the last panel
    for ax in axes[0]:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    axes[0][-1].legend(list(handles.values()), list(handles), fontsize=8)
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
