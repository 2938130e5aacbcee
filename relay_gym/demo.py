"""Play one episode of each scenario and write a picture of it (``make demo``).

Usage: ``python -m relay_gym.demo [--agents K] [--seed S] [--policy NAME] [--out DIR]``. Writes
``DIR/episodes.png`` (one panel per scenario) and prints each episode's metrics. ``--policy`` is
any policy of ``relay-eval`` (a name such as baseline, random or passive, a model file or an entry
point; default baseline), resolved and played by the harness's own code.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from relay_gym.baseline.derived_budget import resolve_budget
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.envs.render import draw_scene
from relay_gym.envs.view_config import metrics_as_python
from relay_gym.evaluation.entry_points import resolve_policy
from relay_gym.evaluation.figures import record_episodes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agents", type=int, default=3, help="number of drones K (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the initial state (default 0)")
    parser.add_argument(
        "--policy", default="baseline", help="a relay-eval policy (default baseline)"
    )
    parser.add_argument("--out", type=Path, default=Path("demo"), help="output folder")
    args = parser.parse_args(argv)
    fig = Figure(figsize=(13, 8.5), dpi=90)
    FigureCanvasAgg(fig)
    for i, scenario in enumerate(SCENARIOS):
        try:
            config = resolve_budget(RelayConfig.for_scenario(scenario, n_agents=args.agents))
            policy = resolve_policy(args.policy, config, args.seed)
        except ValueError as exc:
            parser.exit(2, f"relay_gym.demo: error: {exc}\n")
        # the state RelayEnv.reset(seed=S) draws: one state from the generator seeded S
        states = sample_initial_states(config, 1, np.random.default_rng(args.seed))
        recording = record_episodes(policy, config, states)
        trace = recording.trace(0)
        metrics = metrics_as_python(recording.metrics, 0)
        shown = ", ".join(
            f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in metrics.items()
        )
        print(f"{scenario:8s} K={args.agents} policy={args.policy}: {shown}")
        ax = fig.add_subplot(2, 2, i + 1)
        draw_scene(ax, config, trace, title=f"{scenario}, K={args.agents}, {args.policy}")
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "episodes.png"
    fig.savefig(path)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
