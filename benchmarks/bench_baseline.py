"""Benchmark of the baseline: plan + executed episode, states per second.

    .venv/bin/python benchmarks/bench_baseline.py              # K in {1, 5, 9} x 4 scenarios
    .venv/bin/python benchmarks/bench_baseline.py --grid       # + the paper's whole grid
    .venv/bin/python benchmarks/bench_baseline.py --reference  # the 500 reference states

The grid is 4 scenarios x K in {1, 3, 5, 7, 9} x 10,000 states, split into (scenario, K, chunk)
jobs for a process pool over all cores. States come from ``sample_initial_states`` with the
generator ``np.random.default_rng(seed + K)`` (the same states in every scenario).
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from relay_gym.baseline import BaselinePolicy
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.core.rollout import rollout
from relay_gym.evaluation.states import load_states

REFERENCE = Path(__file__).resolve().parents[2] / "shared" / "reference"


def _job(args: tuple[str, int, int, int, int]) -> dict:
    scenario, K, seed, start, stop = args
    cfg = RelayConfig.for_scenario(scenario, n_agents=K)
    states = sample_initial_states(cfg, stop, np.random.default_rng(seed + K)).subset(
        slice(start, stop)
    )
    m = rollout(BaselinePolicy(cfg), cfg, states)
    return {"scenario": scenario, "K": K, **{k: m[k] for k in ("success", "T_del", "D_tot", "V")}}


def speed(n: int, seed: int) -> None:
    print(
        f"{'scenario':9} {'K':>2} {'states/s':>9} {'success':>8} {'V':>8} {'T_del':>6} {'D_tot':>6}"
    )
    for scenario in SCENARIOS:
        for K in (1, 5, 9):
            t0 = time.perf_counter()
            r = _job((scenario, K, seed, 0, n))
            dt = time.perf_counter() - t0
            print(
                f"{scenario:9} {K:2d} {n / dt:9.0f} {r['success'].mean():8.4f} {r['V'].mean():8.4f}"
                f" {r['T_del'].mean():6.2f} {r['D_tot'].mean():6.2f}",
                flush=True,
            )


def grid(n: int, seed: int, workers: int, chunk: int) -> None:
    jobs = [
        (scenario, K, seed, start, min(start + chunk, n))
        for K in (9, 7, 5, 3, 1)  # longest first
        for scenario in SCENARIOS
        for start in range(0, n, chunk)
    ]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        results = list(pool.map(_job, jobs))
    dt = time.perf_counter() - t0
    cells: dict[tuple[str, int], list[dict]] = {}
    for r in results:
        cells.setdefault((r["scenario"], r["K"]), []).append(r)
    print(f"grid: {len(jobs)} jobs, {4 * 5 * n} episodes, {dt:.1f} s with {workers} workers")
    print(
        f"{'scenario':9} {'K':>2} {'n':>6} {'success':>8} {'mean V':>8} {'T_del':>6} {'D_tot':>6}"
    )
    for (scenario, K), parts in sorted(
        cells.items(), key=lambda x: (list(SCENARIOS).index(x[0][0]), x[0][1])
    ):
        cat = {k: np.concatenate([p[k] for p in parts]) for k in ("success", "T_del", "D_tot", "V")}
        print(
            f"{scenario:9} {K:2d} {cat['V'].size:6d} {cat['success'].mean():8.4f} "
            f"{cat['V'].mean():8.4f} {cat['T_del'][cat['success']].mean():6.2f} "
            f"{cat['D_tot'].mean():6.2f}"
        )


def reference() -> None:
    states = load_states(REFERENCE / "states_K3_first500.csv").states
    with open(REFERENCE / "baseline_reported_K3_iso_nojam_first500.csv") as f:
        rows = list(csv.DictReader(f))
    ref = {
        k: np.array([float(r[c]) for r in rows])
        for k, c in (("V", "value"), ("T_del", "delivery_time"), ("D_tot", "agent_sum_distance"))
    }
    cfg = RelayConfig(n_agents=3)
    m = rollout(BaselinePolicy(cfg), cfg, states)
    print("500 reference states, K = 3, iso, no jammer")
    print(f"{'':28} {'mean V':>8} {'T_del':>6} {'D_tot':>6}")
    for name, r in (("this baseline (executed)", m), ("reference (bookkeeping)", ref)):
        print(f"{name:28} {r['V'].mean():8.4f} {r['T_del'].mean():6.2f} {r['D_tot'].mean():6.2f}")
    print(f"success of the executed baseline: {m['success'].mean():.3f}")
    dv = m["V"] - ref["V"]
    shorter = (m["T_del"] < ref["T_del"]).sum()
    longer = (m["T_del"] > ref["T_del"]).sum()
    print(
        f"per state: V higher in {(dv > 1e-9).sum()}, lower in {(dv < -1e-9).sum()}; "
        f"T_del shorter in {shorter}, longer in {longer}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--n", type=int, default=2000, help="states per (scenario, K) for the speed table"
    )
    ap.add_argument("--grid", action="store_true", help="also time the paper's whole grid")
    ap.add_argument("--grid-n", type=int, default=10_000, help="states per grid cell")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--chunk", type=int, default=2500, help="states per grid job")
    ap.add_argument("--reference", action="store_true", help="only the reference comparison")
    ap.add_argument("--seed", type=int, default=2024)
    args = ap.parse_args()
    if args.reference:
        reference()
        return
    speed(args.n, args.seed)
    if args.grid:
        grid(args.grid_n, args.seed, args.workers, args.chunk)


if __name__ == "__main__":
    main()
