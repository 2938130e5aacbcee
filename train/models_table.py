"""Evaluate every model of models/models.csv with relay-eval and print the README's tables.

    .venv/bin/python train/models_table.py [--n-states 1000] [--seed SEED] [--out eval/out/models]

For each row: ``relay-eval --policy models/<file> --agents K --scenario S --n-states N
--fallback baseline --out OUT/<seed>/<file stem> --no-progress`` (the baseline is added for the
pairing; a folder already complete is read, not played again; a team-size-invariant model is
played at every K of its ``eval_K`` column), then one Markdown table with, per model (named
with its models.csv ``recipe``) and K, success, V (mean and IQM with 95 % intervals), T_del,
D_tot, the paired difference to the baseline, the share of states where it beats the baseline,
and the same with the baseline fallback; and the baseline's own row per (scenario, K). A folder
whose summary already holds the model is read as it is (delete it after retraining a model). The
default seed is the fixed evaluation sets'; another ``--seed`` gives states nobody has tuned to.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
FIXED_SEED = 20250101


def _read_summary(folder: Path) -> dict[tuple[str, str], dict[str, str]]:
    """The summary rows of a relay-eval folder by (K, policy)."""
    with open(folder / "summary.csv", newline="") as fh:
        return {(row["K"], row["policy"]): row for row in csv.DictReader(fh)}


def eval_agents(model: dict[str, str]) -> list[str]:
    """The K a models.csv row is evaluated at: its ``eval_K`` (space-separated; a
    team-size-invariant model, whose ``K`` is the K it was trained on), else its ``K``."""
    return (model.get("eval_K") or "").split() or [model["K"]]


def _ci(row: dict[str, str], col: str, digits: int, scale: float = 1.0, sign: bool = False) -> str:
    fmt = f"{{:{'+' if sign else ''}.{digits}f}}"
    est, lo, hi = (scale * float(row[c]) for c in (col, f"{col}_lo", f"{col}_hi"))
    return f"{fmt.format(est)} [{fmt.format(lo)}, {fmt.format(hi)}]"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n-states", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=FIXED_SEED)
    parser.add_argument("--out", type=Path, default=REPO / "eval" / "out" / "models")
    args = parser.parse_args(argv)
    with open(REPO / "models" / "models.csv", newline="") as fh:
        models = list(csv.DictReader(fh))
    head = ("| model | scenario | K | success % | V mean [95% CI] | V IQM [95% CI] "
            "| T_del (succ.) | D_tot | dV vs baseline [95% CI] | beats baseline % "
            "| success % +fallback | V mean +fallback | dV +fallback |")  # fmt: skip
    lines = [head, "|" + "---|" * 13]
    baselines: dict[tuple[str, str], dict[str, str]] = {}
    for m in models:
        label = f"models/{m['file']}"
        folder = args.out / str(args.seed) / Path(m["file"]).stem
        ks = eval_agents(m)
        cmd = [sys.executable, "-m", "relay_gym.evaluation.cli", "--policy", label,
               "--agents", *ks, "--scenario", m["scenario"], "--n-states", str(args.n_states),
               "--seed", str(args.seed), "--fallback", "baseline", "--out", str(folder),
               "--no-progress"]  # fmt: skip
        rows = _read_summary(folder) if (folder / "summary.csv").exists() else {}
        if any((K, f"{label}+fallback") not in rows for K in ks):  # a finished folder is read
            print("$ relay-eval " + " ".join(cmd[3:]), file=sys.stderr, flush=True)
            subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL)
            rows = _read_summary(folder)
        for K in ks:
            own, fb = rows[(K, label)], rows[(K, f"{label}+fallback")]
            baselines[(m["scenario"], K)] = rows[(K, "baseline")]
            lines.append(
                f"| `{m['file']}` ({m['algorithm']}, {m.get('recipe') or 'from scratch'}) "
                f"| {m['scenario']} | {K} "
                f"| {_ci(own, 'success_rate', 1, 100.0)} | {_ci(own, 'V_mean', 3)} "
                f"| {_ci(own, 'V_iqm', 3)} | {float(own['T_del_mean']):.1f} "
                f"| {float(own['D_tot_mean']):.2f} | {_ci(own, 'dV_mean', 3, sign=True)} "
                f"| {100 * float(own['win_share']):.1f} | {100 * float(fb['success_rate']):.1f} "
                f"| {float(fb['V_mean']):.3f} | {_ci(fb, 'dV_mean', 3, sign=True)} |"
            )
    for (scenario, K), b in sorted(baselines.items(), key=lambda kv: (kv[0][0], int(kv[0][1]))):
        lines.append(
            f"| baseline | {scenario} | {K} | {_ci(b, 'success_rate', 1, 100.0)} "
            f"| {_ci(b, 'V_mean', 3)} | {_ci(b, 'V_iqm', 3)} | {float(b['T_del_mean']):.1f} "
            f"| {float(b['D_tot_mean']):.2f} | | | | | |"
        )
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
