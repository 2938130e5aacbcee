"""``report.md``: the report's status line, its table and the cells that are not in it."""

from __future__ import annotations

from relay_gym.sweep.report_cells import CELL_STATES
from relay_gym.sweep.settings_check import labelled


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


def cost_lines(states: list[dict]) -> list[str]:
    """The "Cost" section: per (algorithm, scenario, K) of the finished cells, the game steps
    and relay-train minutes summed over seeds, then each algorithm's total."""
    cost: dict[tuple, list[float]] = {}
    for r in states:
        if r["state"] == "finished" and r["game_steps"]:
            c = cost.setdefault((r["algorithm"], r["scenario"], r["K"]), [0, 0, 0.0])
            c[0] += 1
            c[1] += int(r["game_steps"])
            c[2] += float(r["train_minutes"] or 0.0)
    if not cost:
        return []
    lines = ["", "Cost of the finished cells (status.json: game steps and relay-train's wall "
             "clock, summed over seeds):", "",
             "| algorithm | scenario | K | seeds | game steps | training minutes |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    lines += [f"| {a} | {s} | {k} | {n} | {steps:,} | {minutes:.1f} |"
              for (a, s, k), (n, steps, minutes) in cost.items()]  # fmt: skip
    for algo in dict.fromkeys(a for a, _, _ in cost):
        mine = [c for (a, _, _), c in cost.items() if a == algo]
        lines.append(
            f"| {algo} | all | all | {sum(c[0] for c in mine)} | "
            f"{sum(c[1] for c in mine):,} | {sum(c[2] for c in mine):.1f} |"
        )
    return lines


def _label(row: dict) -> str:
    label = "; ".join(labelled(row["algorithm"], r) for r in row["recipe"].split("; "))
    return f"{label} (best model)" if row.get("played") == "best" else label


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
        "warm-started from an expert says so in brackets, and so does one played by each "
        "run's best model by its own held-out evaluations (the grid's play: best) instead of "
        "its final one; cells.csv lists every cell.",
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
    lines += cost_lines(states)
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
