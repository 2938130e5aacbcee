"""Train a tiny PPO model for the evaluation harness and save it with its metadata.

The model shares one policy over the K drones of a game (the one-slot-per-drone view of
:func:`relay_gym.envs.sb3_vec_env.slot_vec_env`,
local observations, discrete actions) and is trained
at the training horizon C_time = 1.0. It is saved with
:func:`relay_gym.models.sb3.save_sb3_model`, which writes ``NAME.zip`` and, beside it,
``NAME.meta.json`` (what ``relay-eval`` needs to play it). It is a demonstration of the model
path through the harness, far from a trained policy.

Example::

    .venv/bin/python train/train_tiny_ppo.py --agents 3 --scenario iso --steps 60000 \\
        --out docs/data/harness_demo/ppo_tiny_iso_K3.zip
    relay-eval --policy baseline passive random docs/data/harness_demo/ppo_tiny_iso_K3.zip \\
        --scenario iso --agents 3 --fallback baseline
"""

from __future__ import annotations

import argparse
import sys
import time

from relay_gym.core.config import SCENARIOS, RelayConfig


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="train_tiny_ppo.py",
        description=(
            "Train a tiny PPO model (one policy shared by the K drones, local observations, "
            "discrete actions, C_time = 1.0) and save it with the metadata relay-eval reads."
        ),
    )
    parser.add_argument("--agents", type=int, default=3, metavar="K", help="drones K (default: 3)")
    parser.add_argument(
        "--scenario", choices=list(SCENARIOS), default="iso", help="scenario (default: iso)"
    )
    parser.add_argument(
        "--steps",
        type=int,
        default=60_000,
        help="training steps, counted in drone slots: K per game step (default: 60000)",
    )
    parser.add_argument(
        "--games", type=int, default=64, help="games played in parallel (default: 64)"
    )
    parser.add_argument(
        "--net", type=int, nargs="+", default=[64, 64], metavar="UNITS",
        help="hidden layer sizes of the policy and value networks (default: 64 64)",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, help="seed of env and PPO (default: 0)")
    parser.add_argument(
        "--out",
        default="docs/data/harness_demo/ppo_tiny_iso_K3.zip",
        metavar="PATH",
        help="model file to write; NAME.meta.json goes beside it (default: %(default)s)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Train and save; returns the exit status."""
    args = build_parser().parse_args(argv)
    from stable_baselines3 import PPO

    from relay_gym.envs.sb3_vec_env import slot_vec_env
    from relay_gym.models.sb3 import save_sb3_model

    config = RelayConfig.for_scenario(args.scenario, n_agents=args.agents, horizon_factor=1.0)
    venv = slot_vec_env(
        args.games, config=config, action_type="discrete", observation="local", seed=args.seed
    )
    # each update: 64 steps of every slot (games x K), 4 epochs of 8 minibatches
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=64,
        batch_size=64 * venv.num_envs // 8,
        n_epochs=4,
        seed=args.seed,
        device="cpu",
        policy_kwargs={"net_arch": list(args.net)},
        verbose=0,
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    took = time.perf_counter() - t0
    path = save_sb3_model(
        model,
        args.out,
        venv,
        extra={"total_timesteps": args.steps, "seed": args.seed, "games": args.games,
               "net_arch": list(args.net), "script": "train/train_tiny_ppo.py"},
    )  # fmt: skip
    size = path.stat().st_size
    print(f"train_tiny_ppo: trained {args.steps} steps in {took:.1f} s; wrote {path} "
          f"({size / 1024:.0f} KiB) and its metadata")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
