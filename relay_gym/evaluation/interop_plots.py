"""rliable's figures of V / baseline V per learner: ``performance_profile.png`` (the fraction
of (run, task) scores above each tau, with 95% bootstrap bands) and ``aggregate_intervals.png``
(median, IQM, mean and optimality gap, each with a 95% stratified bootstrap interval). Needs the
optional extra ``rliable``."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def plot_rliable(
    score_dict: dict[str, np.ndarray], out: str | os.PathLike, reps: int = 2000, seed: int = 0
) -> list[Path]:
    """rliable's performance profile and aggregate intervals of V / baseline V per learner
    (``score_dict``: {learner: (runs, tasks)}), written to ``out``; returns the figures' paths.

    Raises ``ImportError`` with the install line when rliable is missing."""
    try:
        from rliable import library as rly
        from rliable import metrics, plot_utils
    except ImportError as exc:
        raise ImportError("interop: --plots needs rliable: pip install -e '.[rliable]'") from exc
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    np.random.seed(seed)  # rliable's bootstrap draws from numpy's global generator
    all_scores = np.concatenate([a.ravel() for a in score_dict.values()])
    tau = np.linspace(min(0.0, float(all_scores.min())), max(1.2, float(all_scores.max())), 61)
    profiles, profile_cis = rly.create_performance_profile(score_dict, tau, reps=reps)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_utils.plot_performance_profiles(
        profiles,
        tau,
        performance_profile_cis=profile_cis,
        ax=ax,
        xlabel=r"V / baseline V ($\tau$)",
        ylabel=r"fraction of (run, task) with score $> \tau$",
    )
    ax.legend(list(score_dict), loc="lower left")
    profile_path = out / "performance_profile.png"
    fig.savefig(profile_path, dpi=120, bbox_inches="tight")
    plt.close(fig)

    def aggregates(x: np.ndarray) -> np.ndarray:
        return np.array(
            [
                metrics.aggregate_median(x),
                metrics.aggregate_iqm(x),
                metrics.aggregate_mean(x),
                metrics.aggregate_optimality_gap(x),
            ]
        )

    points, intervals = rly.get_interval_estimates(score_dict, aggregates, reps=reps)
    fig, _ = plot_utils.plot_interval_estimates(
        points,
        intervals,
        metric_names=["Median", "IQM", "Mean", "Optimality gap"],
        algorithms=list(score_dict),
        xlabel="V / baseline V",
        row_height=max(0.37, 1.5 / len(score_dict)),
        xlabel_y_coordinate=-0.3,
    )
    aggregate_path = out / "aggregate_intervals.png"
    fig.savefig(aggregate_path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return [profile_path, aggregate_path]
