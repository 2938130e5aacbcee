"""Budget table vs derived budget: a Markdown comparison and a plot of budget against R.

.venv/bin/python -m relay_gym.baseline.budget_plot --out notes/budget_vs_R.png
"""

from __future__ import annotations

import argparse

import numpy as np

from relay_gym.baseline.derived_budget import derived_budget, dimensioning_samples
from relay_gym.core.budget import table_budget
from relay_gym.core.config import RelayConfig


def comparison_markdown(ks: range = range(1, 21)) -> str:
    """Markdown table: table vs derived budget at R = K, K + 2, K + 4, relative difference."""
    lines = [
        "| K |" + " R | table | derived | diff % |" * 3,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for K in ks:
        cfg = RelayConfig(n_agents=K, budget="derived")
        cells = [str(K)]
        for R in (K, K + 2, K + 4):
            t = float(table_budget(R, K))
            d = float(derived_budget(cfg, np.array(float(R))))
            cells += [str(R), f"{t:.3f}", f"{d:.3f}", f"{100 * (d - t) / t:+.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(path: str, ks: tuple[int, ...] = (1, 3, 5, 7, 9)) -> None:
    """Budget against R for several K: table (dashed), derived fit (solid), samples (dots)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for K in ks:
        cfg = RelayConfig(n_agents=K, budget="derived")
        R = np.linspace(K, K + 4, 41)
        (line,) = ax.plot(R, derived_budget(cfg, R), label=f"K={K} derived")
        ax.plot(R, table_budget(R, K), "--", color=line.get_color(), label=f"K={K} table")
        ax.plot(R, dimensioning_samples(cfg, R), ".", color=line.get_color(), ms=3)
    ax.set_xlabel("R [R_com]")
    ax.set_ylabel("budget(R; K)")
    ax.set_title(
        "Budget: paper table (dashed) vs derived from the executed baseline (solid, samples)"
    )
    ax.title.set_fontsize(9)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="budget_vs_R.png", help="PNG file for the plot")
    args = ap.parse_args()
    print(comparison_markdown())
    plot(args.out)
    print(f"plot written to {args.out}")


if __name__ == "__main__":
    main()
