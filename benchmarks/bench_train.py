"""Training throughput of relay-train's SB3 path, the learner included: game steps/s and
agent-steps/s.

Usage: ``python benchmarks/bench_train.py [--agents 3 5 9] [--ppo-steps N] [--sac-steps N]``.
For PPO (discrete actions) and SAC (continuous) on the slot view (one slot per drone, one
shared policy) and the game view (one centralized policy), K in {3, 5, 9}, it builds the env and
model exactly as ``relay-train`` does with its defaults (``relay_gym/training/conf/defaults.yaml``,
no aids, no evaluation, no checkpoints) and times ``model.learn`` over a fixed number of game
steps (PPO: whole updates; SAC: after ``learning_starts``, one gradient step per env step). A
game step is one game advancing one step (all K drones); an agent-step is one drone advancing
one step (game steps x K). Torch runs one thread, as relay-train sets it.
"""

from __future__ import annotations

import argparse
import time

from relay_gym.training.envs import training_vec_env
from relay_gym.training.loader import TrainArgs, resolve_settings
from relay_gym.training.sb3_train import build_model, training_config


def bench(algo: str, view: str, K: int, steps: int) -> tuple[float, dict]:
    """Game steps/s of ``model.learn`` for ``steps`` game steps, and the settings used."""
    import torch

    torch.set_num_threads(1)
    settings = resolve_settings(TrainArgs(algo=algo, agents=K, steps=steps, view=view))
    config = training_config(settings)
    env = training_vec_env(view, settings.n_games, config, action_type=settings.action_type,
                           seed=0)  # fmt: skip
    model = build_model(settings, env)
    spg = K if view == "slot" else 1
    warm = settings.hyperparams.get("learning_starts", 0)
    if warm:
        model.learn(warm + env.num_envs)  # fill the buffer to learning_starts first
    start_steps = model.num_timesteps
    t0 = time.perf_counter()
    model.learn(steps * spg, reset_num_timesteps=False)
    took = time.perf_counter() - t0
    done = (model.num_timesteps - start_steps) / spg
    return done / took, settings


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agents", type=int, nargs="+", default=[3, 5, 9], metavar="K")
    parser.add_argument("--ppo-steps", type=int, default=50_000, help="game steps per PPO case")
    parser.add_argument("--sac-steps", type=int, default=2_000, help="game steps per SAC case")
    args = parser.parse_args(argv)
    print(f"{'algo':<6}{'view':<6}{'K':>3}{'games':>7}{'game-steps/s':>14}{'agent-steps/s':>15}")
    for algo, steps in (("ppo", args.ppo_steps), ("sac", args.sac_steps)):
        for view in ("slot", "game"):
            for K in args.agents:
                rate, s = bench(algo, view, K, steps)
                print(f"{algo:<6}{view:<6}{K:>3}{s.n_games:>7}{rate:>14,.0f}{rate * K:>15,.0f}",
                      flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
