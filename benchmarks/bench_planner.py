"""Benchmark of the planner against the baseline on held-out states (not the evaluation sets).

    .venv/bin/python benchmarks/bench_planner.py                 # 500 states per (scenario, K)
    .venv/bin/python benchmarks/bench_planner.py --n 2000 --seed 777

For every scenario and K in {1, 3, 5, 7, 9}: states from ``sample_initial_states`` with the
generator ``np.random.default_rng(seed + K)`` (seed 777 by default, not the evaluation sets'
seed); the baseline and the planner played on them (one batched rollout each); printed: the
planner's states/s and ms per state (wall clock, and CPU time of this process: on a shared
machine the CPU figure is the one that does not depend on the load), both success rates, both
mean V, the paired gain of the planner in % of the baseline's mean V with a 95% normal interval
of the mean paired difference, the share of states where the planner is better, and the smallest
paired difference (never negative: the baseline is among the planner's candidates).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from relay_gym.baseline import BaselinePolicy
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.core.rollout import rollout
from relay_gym.planner import PlannerPolicy

AGENTS = (1, 3, 5, 7, 9)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=500, help="states per (scenario, K)")
    parser.add_argument("--seed", type=int, default=777, help="held-out seed (+ K)")
    args = parser.parse_args()
    print(
        f"{'scenario':9} {'K':>2} {'states/s':>8} {'ms/state':>8} {'cpu ms':>6} "
        f"{'succ_b':>6} {'succ_p':>6} "
        f"{'V_base':>7} {'V_plan':>7} {'gain % [95% CI]':>22} {'better':>6} {'min dV':>8}"
    )
    total = cpu_total = 0.0
    for scenario in SCENARIOS:
        for K in AGENTS:
            cfg = RelayConfig.for_scenario(scenario, n_agents=K)
            states = sample_initial_states(cfg, args.n, np.random.default_rng(args.seed + K))
            base = rollout(BaselinePolicy(cfg), cfg, states)
            t0, c0 = time.perf_counter(), time.process_time()
            plan = rollout(PlannerPolicy(cfg), cfg, states)
            dt, cpu = time.perf_counter() - t0, time.process_time() - c0
            total += dt
            cpu_total += cpu
            d = plan["V"] - base["V"]
            half = 1.96 * d.std(ddof=1) / np.sqrt(d.shape[0])
            scale = 100.0 / base["V"].mean()
            ci = f"{d.mean() * scale:+.2f} [{(d.mean() - half) * scale:+.2f}, " + (
                f"{(d.mean() + half) * scale:+.2f}]"
            )
            print(
                f"{scenario:9} {K:2d} {args.n / dt:8.0f} {1000 * dt / args.n:8.2f} "
                f"{1000 * cpu / args.n:6.2f} "
                f"{base['success'].mean():6.3f} {plan['success'].mean():6.3f} "
                f"{base['V'].mean():7.4f} {plan['V'].mean():7.4f} {ci:>22} "
                f"{(d > 1e-12).mean():6.3f} {d.min():+8.1e}",
                flush=True,
            )
    n_all = args.n * len(SCENARIOS) * len(AGENTS)
    print(
        f"planner: {n_all} states in {total:.1f} s wall, {cpu_total:.1f} s CPU "
        f"({1000 * total / n_all:.2f} ms wall, {1000 * cpu_total / n_all:.2f} ms CPU per state, "
        f"one process; the states are spread evenly over scenarios and K, as in the paper's grid)"
    )


if __name__ == "__main__":
    main()
