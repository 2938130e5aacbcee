"""The README's figures of the shipped models, from the folders that train/models_table.py wrote.

    .venv/bin/python train/models_figures.py [--out docs/figures]

* ``paired_MAPPO_*``: MAPPO against the baseline, one panel per (scenario, K) of the shipped MAPPO
  models; ``paired_MADDPG_*`` the same for MADDPG (isotropic); ``paired_PPO-planner_*`` for the
  PPO models warm-started from the planner. Each merges the per-model ``results.csv`` of
  ``eval/out/models/20250101/`` into one CSV with the model label replaced by the algorithm's
  and runs ``relay-eval plot paired`` on it.
* ``trajectories_models_iso_K<K>``: baseline, MAPPO and MADDPG from the first two fixed states of
  the largest isotropic K that has both a MAPPO and a MADDPG model (``relay-eval plot
  trajectories``).
* ``learning_curve_models``: the held-out evaluation curves of the runs of the shipped isotropic
  MAPPO, MADDPG and planner-warm-started PPO models that are still in ``runs/``
  (``relay-eval plot learning-curve``).
"""

from __future__ import annotations

import argparse
import csv
import shlex
import subprocess
import sys
from pathlib import Path

from relay_gym.models.envelope import FROM_SCRATCH, recipe_label

REPO = Path(__file__).resolve().parents[1]
EVAL = REPO / "eval" / "out" / "models" / "20250101"
#: Per figure label: the file-name prefix and the models.csv ``recipe`` of its models (a
#: warm-started model is never drawn as a from-scratch one).
GROUPS = {
    "MAPPO": ("mappo_", FROM_SCRATCH),
    "MADDPG": ("maddpg_", FROM_SCRATCH),
    "PPO-planner": ("ppo_pl_", recipe_label("planner")),
}


def relay_eval(*args: str) -> None:
    print("$ relay-eval " + " ".join(args), file=sys.stderr, flush=True)
    subprocess.run([sys.executable, "-m", "relay_gym.evaluation.cli", *args], cwd=REPO, check=True)


def merged_results(
    label: str, prefix: str, recipe: str, models: list[dict[str, str]]
) -> Path | None:
    """One results CSV of every evaluated model of a group (file-name ``prefix`` and models.csv
    ``recipe``), relabelled ``label``."""
    out = EVAL.parent / f"merged_{label}.csv"
    rows, header = [], None
    for m in models:
        if not m["file"].startswith(prefix) or m["recipe"] != recipe:
            continue
        folder = EVAL / Path(m["file"]).stem
        if not (folder / "results.csv").exists():
            continue
        with open(folder / "results.csv", newline="") as fh:
            reader = csv.DictReader(fh)
            header = reader.fieldnames
            for r in reader:
                if r["policy"] == f"models/{m['file']}":
                    rows.append({**r, "policy": label})
                elif r["policy"] == "baseline":
                    rows.append(r)
    if not rows or header is None:
        return None
    with open(out, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=header, lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "figures")
    args = parser.parse_args(argv)
    with open(REPO / "models" / "models.csv", newline="") as fh:
        models = list(csv.DictReader(fh))
    for label, (prefix, recipe) in GROUPS.items():
        csv_path = merged_results(label, prefix, recipe, models)
        if csv_path is not None:
            relay_eval(
                "plot",
                "paired",
                "--results",
                str(csv_path),
                "--policy",
                label,
                "--out",
                str(args.out / f"paired_{label}"),
            )
    iso = {
        (m["algorithm"], int(m["K"])): m["file"]
        for m in models
        if m["scenario"] == "iso" and m["recipe"] == FROM_SCRATCH
    }
    both = [K for (a, K) in iso if a == "mappo" and ("maddpg", K) in iso]
    if both:
        K = max(both)
        relay_eval(
            "plot",
            "trajectories",
            "--policy",
            "baseline",
            f"models/{iso[('mappo', K)]}",
            f"models/{iso[('maddpg', K)]}",
            "--agents",
            str(K),
            "--scenario",
            "iso",
            "--states",
            "0",
            "1",
            "--out",
            str(args.out / f"trajectories_models_iso_K{K}"),
        )
    shown = [
        m
        for m in models
        if m["scenario"] == "iso"
        and (m["algorithm"] in ("mappo", "maddpg") or m["file"].startswith("ppo_pl_"))
    ]
    pairs = []  # (label, run folder of the command that trained it)
    for m in shown:
        words = shlex.split(m["command"], comments=True)
        run = REPO / words[words.index("--out") + 1]
        if (run / "tb").is_dir():
            pairs.append((Path(m["file"]).stem, run))
    if pairs:
        relay_eval(
            "plot",
            "learning-curve",
            *[str(r) for _, r in pairs],
            "--labels",
            *[label for label, _ in pairs],
            "--out",
            str(args.out / "learning_curve_models"),
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
