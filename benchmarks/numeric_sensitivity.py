"""How far the default evaluation's results move when its inputs move by one ulp.

Another CPU or numpy build computes the game's floats (cos, sin, sqrt, exp, log10 through numpy's
SIMD paths, BLAS) with different last bits. This script measures what such last-bit differences
can do to the per-state results of the default ``relay-eval`` run (the baseline on the first N
fixed states of K = 3, all four scenarios): every float of every initial state is moved by one
ulp (``np.nextafter``) towards +inf and, in a second run, towards -inf, and the rows are compared
with those of the unmoved states.

    python benchmarks/numeric_sensitivity.py [--n-states 1000] [--out /tmp/sensitivity]

It prints, per direction: the largest relative difference of ``V``, ``D_tot``, ``budget`` and
``R`` over states where ``success`` and ``T_del`` agree, and the states (scenario, idx) where a
discrete field (``success``, ``T_del``) changed, with both values. The tolerance of
``tests/evaluation/test_default_eval_unchanged.py`` and what it allows at numerical boundaries
come from this measurement (README, Guarantees).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import InitialStates
from relay_gym.evaluation import cli as eval_cli
from relay_gym.evaluation.states import evaluation_states, save_states

FLOAT_FIELDS = ("V", "D_tot", "budget", "R")
DISCRETE_FIELDS = ("success", "T_del")


def nudged(states: InitialStates, direction: float) -> InitialStates:
    """``states`` with every float moved by one ulp towards ``direction`` (+inf or -inf)."""
    fields = {}
    for name in ("R", "agent_pos", "agent_phi", "jammer_pos", "jammer_vel"):
        value = np.asarray(getattr(states, name), dtype=np.float64)
        fields[name] = np.nextafter(value, direction)
    return InitialStates(**fields)


def rows_by_key(path: Path) -> dict[tuple[str, int], dict[str, str]]:
    """The rows of a results.csv keyed by (scenario, idx)."""
    with open(path, newline="") as fh:
        return {(r["scenario"], int(r["idx"])): r for r in csv.DictReader(fh)}


def evaluate(states_file: Path, out: Path) -> dict[tuple[str, int], dict[str, str]]:
    """The baseline's rows on the states of ``states_file``, all four scenarios."""
    argv = ["--states", str(states_file), "--out", str(out), "--no-progress"]
    if eval_cli.main(argv) != 0:
        raise SystemExit(f"relay-eval failed on {states_file}")
    return rows_by_key(out / "results.csv")


def compare(base: dict, other: dict) -> tuple[dict[str, float], list[str]]:
    """(largest relative difference per float field, descriptions of discrete changes)."""
    worst = dict.fromkeys(FLOAT_FIELDS, 0.0)
    flips = []
    for key, a in base.items():
        b = other[key]
        changed = [f for f in DISCRETE_FIELDS if a[f] != b[f]]
        if changed:
            what = ", ".join(f"{f} {a[f]} -> {b[f]}" for f in changed)
            flips.append(f"{key[0]} idx {key[1]}: {what} (V {a['V']} -> {b['V']})")
            continue
        for f in FLOAT_FIELDS:
            x, y = float(a[f]), float(b[f])
            scale = max(abs(x), abs(y))
            if scale > 0:
                worst[f] = max(worst[f], abs(x - y) / scale)
    return worst, flips


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n-states", type=int, default=1000)
    p.add_argument("--out", default="/tmp/relay_numeric_sensitivity")
    ns = p.parse_args()
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    idx, states = evaluation_states(RelayConfig(n_agents=3), ns.n_states)
    runs = {}
    for label, direction in (("unmoved", None), ("+1 ulp", np.inf), ("-1 ulp", -np.inf)):
        moved = states if direction is None else nudged(states, direction)
        name = label.replace(" ", "").replace("+", "up").replace("-", "down")
        path = out / f"states_{name}.csv"
        save_states(path, moved, idx)
        runs[label] = evaluate(path, out / f"eval_{name}")
    print(f"default evaluation, {ns.n_states} states x 4 scenarios, inputs moved by one ulp")
    for label in ("+1 ulp", "-1 ulp"):
        worst, flips = compare(runs["unmoved"], runs[label])
        rel = ", ".join(f"{f} {worst[f]:.2e}" for f in FLOAT_FIELDS)
        print(f"{label}: largest relative difference where discrete fields agree: {rel}")
        print(f"{label}: {len(flips)} states with a changed success or T_del")
        for line in flips:
            print(f"    {line}")


if __name__ == "__main__":
    main()
