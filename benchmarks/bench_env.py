"""Throughput of the engine's views: env-steps/s and agent-steps/s.

Usage: ``python benchmarks/bench_env.py [--seconds S]``. For K in {1, 5, 9} and the scenarios
isotropic and directional + jammer it measures the single Gymnasium env (``RelayEnv.step``
with pre-drawn random actions, resetting at episode ends) and the native vector env at
n_envs in {1, 64, 1024} (autoreset included). An env-step is one game advancing one step; an
agent-step is one drone advancing one step (env-steps x K). Prints one table row per case.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from relay_gym.envs.env import RelayEnv
from relay_gym.envs.vector_env import RelayVectorEnv

CASES = [(False, False), (True, True)]
AGENTS = (1, 5, 9)
N_ENVS = (1, 64, 1024)


def _scenario(directional: bool, jammer: bool) -> str:
    return ("dir" if directional else "iso") + ("-jam" if jammer else "")


def bench_single(n_agents: int, directional: bool, jammer: bool, seconds: float) -> float:
    """Env-steps/s of one RelayEnv under uniform random continuous actions."""
    env = RelayEnv(n_agents=n_agents, directional=directional, jammer=jammer)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (4096,) + env.action_space.shape)
    actions = actions.astype(np.float32)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for action in actions[:512]:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        steps += 512
        actions = np.roll(actions, 1, axis=0)
    return steps / (time.perf_counter() - start)


def bench_vector(
    n_agents: int, directional: bool, jammer: bool, n_envs: int, seconds: float
) -> float:
    """Env-steps/s of a RelayVectorEnv of n_envs games under random continuous actions."""
    venv = RelayVectorEnv(
        num_envs=n_envs, n_agents=n_agents, directional=directional, jammer=jammer
    )
    venv.reset(seed=0)
    rng = np.random.default_rng(0)
    pool = rng.uniform(-1, 1, (8,) + venv.action_space.shape).astype(np.float32)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for actions in pool:
            venv.step(actions)
        steps += len(pool)
    return steps * n_envs / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="time per case (default 2)")
    args = parser.parse_args(argv)
    print(
        f"{'view':<14}{'scenario':<10}{'K':>3}{'n_envs':>8}{'env-steps/s':>14}{'agent-steps/s':>16}"
    )
    for directional, jammer in CASES:
        for k in AGENTS:
            rows = [("single env", 1, bench_single(k, directional, jammer, args.seconds))]
            for n in N_ENVS:
                rows.append(
                    ("vector env", n, bench_vector(k, directional, jammer, n, args.seconds))
                )
            for view, n, rate in rows:
                print(
                    f"{view:<14}{_scenario(directional, jammer):<10}{k:>3}{n:>8}"
                    f"{rate:>14,.0f}{rate * k:>16,.0f}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
