"""Agent-steps per second of the SB3 slot VecEnv (one slot per drone), local observations.

    .venv/bin/python benchmarks/bench_marl.py [--steps 300] [--scenarios iso dir-jam]

For each scenario, n_games in {16, 256} and K in {3, 9}: the time of ``venv.step(actions)``
(engine step, observations, rewards, dones, infos, autoreset) over ``--steps`` steps with
pre-drawn random discrete actions, as agent-steps/s = n_games * K * steps / seconds; and, for
comparison, the bare engine step with the same actions. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.envs.sb3_vec_env import slot_vec_env


def time_slot_env(config: RelayConfig, n_games: int, steps: int, seed: int) -> float:
    """Seconds for ``steps`` steps of the slot VecEnv with random discrete actions."""
    venv = slot_vec_env(n_games, config=config, action_type="discrete", seed=seed)
    rng = np.random.default_rng(seed)
    n_actions = venv.action_space.n
    actions = rng.integers(0, n_actions, size=(steps, venv.num_envs))
    venv.reset()
    for a in actions[:10]:  # warm-up
        venv.step(a)
    start = time.perf_counter()
    for a in actions:
        venv.step(a)
    return time.perf_counter() - start


def time_engine(config: RelayConfig, n_games: int, steps: int, seed: int) -> float:
    """Seconds for ``steps`` bare engine steps (with autoreset) with the same kind of actions."""
    engine = RelayEngine(config, n_games)
    rng = np.random.default_rng(seed)
    decoder = ActionDecoder(config, "discrete")
    n_actions = decoder.n_choices
    actions = rng.integers(0, n_actions, size=(steps, n_games, config.n_agents))
    engine.reset(sample_initial_states(config, n_games, rng))
    start = time.perf_counter()
    for a in actions:
        dp, dphi = decoder.decode(a, n_games)
        engine.step(dp, dphi, rng)
        done = engine.done
        if done.any():
            engine.reset(sample_initial_states(config, int(done.sum()), rng), done)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenarios", nargs="+", default=["iso", "dir-jam"], choices=SCENARIOS)
    parser.add_argument("--n-games", nargs="+", type=int, default=[16, 256])
    parser.add_argument("--n-agents", nargs="+", type=int, default=[3, 9])
    args = parser.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average (1 min) at start: {load:.2f}, cpus: {os.cpu_count()}")
    print("| scenario | n_games | K | slot VecEnv agent-steps/s | engine only agent-steps/s |")
    print("|---|---|---|---|---|")
    for name in args.scenarios:
        for n_games in args.n_games:
            for K in args.n_agents:
                config = RelayConfig.for_scenario(name, n_agents=K)
                agent_steps = n_games * K * args.steps
                venv_rate = agent_steps / time_slot_env(config, n_games, args.steps, args.seed)
                engine_rate = agent_steps / time_engine(config, n_games, args.steps, args.seed)
                print(f"| {name} | {n_games} | {K} | {venv_rate:,.0f} | {engine_rate:,.0f} |")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average (1 min) at end: {load:.2f}")


if __name__ == "__main__":
    main()
