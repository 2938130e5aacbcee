"""Play one episode of each scenario and write a picture of it (``make demo``).

Usage: ``python -m relay_gym.demo [--agents K] [--seed S] [--policy baseline|random|passive]
[--out DIR]``. Writes ``DIR/episodes.png`` (one panel per scenario) and prints each episode's
metrics. The baseline is used when available, else random actions.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from relay_gym.core.config import SCENARIOS
from relay_gym.core.policy import BatchPolicy, PassivePolicy, RandomPolicy
from relay_gym.envs.env import RelayEnv
from relay_gym.envs.render import draw_scene


def make_policy(name: str, config, seed: int) -> BatchPolicy:
    """The demo's policy by name."""
    if name == "baseline":
        from relay_gym.baseline import BaselinePolicy

        return BaselinePolicy(config)
    if name == "random":
        return RandomPolicy(seed)
    if name == "passive":
        return PassivePolicy()
    raise ValueError(f"--policy: got {name!r}; allowed: baseline, random, passive")


def play_episode(env: RelayEnv, policy: BatchPolicy, seed: int) -> dict:
    """One episode of ``env`` under ``policy`` (driven through the env's own engine)."""
    env.reset(seed=seed)
    policy.reset_batch(env.engine, np.arange(1))
    while True:
        action = np.asarray(policy.act_batch(env.engine))[0]
        if env.action_type == "continuous":
            action = action.astype(np.float32)
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return info["episode_metrics"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agents", type=int, default=3, help="number of drones K (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the initial state (default 0)")
    parser.add_argument("--policy", default="auto", help="baseline, random, passive or auto")
    parser.add_argument("--out", type=Path, default=Path("demo"), help="output folder")
    args = parser.parse_args(argv)
    policy_name = args.policy
    if policy_name == "auto":
        try:
            import relay_gym.baseline  # noqa: F401

            policy_name = "baseline"
        except ImportError:
            policy_name = "random"
    fig = Figure(figsize=(13, 8.5), dpi=90)
    FigureCanvasAgg(fig)
    for i, (scenario, (directional, jammer)) in enumerate(SCENARIOS.items()):
        env = RelayEnv(n_agents=args.agents, directional=directional, jammer=jammer,
                       render_mode="rgb_array")  # fmt: skip
        metrics = play_episode(env, make_policy(policy_name, env.config, args.seed), args.seed)
        shown = [f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in metrics.items()]
        print(f"{scenario:8s} K={args.agents} policy={policy_name}: " + ", ".join(shown))
        ax = fig.add_subplot(2, 2, i + 1)
        draw_scene(ax, env.config, env.trace(), title=f"{scenario}, K={args.agents}, {policy_name}")
        env.close()
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "episodes.png"
    fig.savefig(path)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
