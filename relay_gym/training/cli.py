"""``relay-train``: train a policy for the relay game into a run folder.

    relay-train --algo ALGO [--view slot|game] [--critic local|global] --scenario S --agents K
        [--action-type discrete|continuous] --steps N --seed SEED --out RUN_DIR
        [--hyperparams FILE] [--set key=value ...] [--resume] [--no-progress]

The algorithm decides the framework: :data:`TRAINERS` maps each ``--algo`` name to
``"module:function"``, a function ``train(args: TrainArgs, settings: dict, run: RunFolder) ->
int`` (the exit status), imported only when that algorithm runs. Another framework adds its
algorithms by adding entries here and its defaults to
:data:`relay_gym.training.settings.DEFAULTS`; everything else (the arguments, the settings with
``--hyperparams`` and ``--set``, the run folder with ``config.yaml``, the refusal to overwrite a
run, ``--resume``) is shared: :func:`main` does it before calling the trainer.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from relay_gym.core.config import ACTION_TYPES, SCENARIOS
from relay_gym.training import marl as _marl  # noqa: F401  (registers the MARL defaults)
from relay_gym.training.run import RunFolder, check_resume_settings
from relay_gym.training.settings import DEFAULTS, TrainArgs, resolve_settings

#: --algo name -> "module:function" of its trainer (see the module docstring).
TRAINERS: dict[str, str] = {
    "ppo": "relay_gym.training.sb3_train:train",
    "a2c": "relay_gym.training.sb3_train:train",
    "sac": "relay_gym.training.sb3_train:train",
    "td3": "relay_gym.training.sb3_train:train",
    # TorchRL / BenchMARL (issue 11): defaults registered by importing relay_gym.training.marl
    "mappo": "relay_gym.training.marl:train",
    "maddpg": "relay_gym.training.marl:train",
    "ippo": "relay_gym.training.marl:train",
    "masac": "relay_gym.training.marl:train",
}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="relay-train",
        description="Train a policy for the relay game (SPEC.md) into a run folder: config.yaml, "
        "TensorBoard logs (tb/), checkpoints/, best_model.zip, final_model.zip. Steps are game "
        "steps (one step of one game, all K drones), whatever the view.",
    )
    p.add_argument("--algo", required=True, choices=sorted(TRAINERS), help="algorithm")
    p.add_argument(
        "--view",
        choices=["slot", "game"],
        default=None,
        help="slot: one policy shared by the drones; game: one centralized policy "
        "on the global state (default: the hyperparameter file's, else slot)",
    )
    p.add_argument(
        "--critic",
        choices=["local", "global"],
        default=None,
        help="global: the value network sees the global state, the actor only the "
        "drone's observation (PPO/A2C, slot view; default: local)",
    )
    p.add_argument("--scenario", choices=list(SCENARIOS), default="iso", help="default: iso")
    p.add_argument("--agents", type=int, default=3, metavar="K", help="drones K (default: 3)")
    p.add_argument(
        "--action-type",
        choices=list(ACTION_TYPES),
        default=None,
        help="default: discrete for ppo/a2c, continuous for sac/td3",
    )
    p.add_argument(
        "--steps",
        type=int,
        default=100_000,
        metavar="N",
        help="training length in game steps, in all (default: 100000)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed (default: 0)")
    p.add_argument("--out", required=True, metavar="RUN_DIR", help="run folder")
    p.add_argument(
        "--hyperparams",
        metavar="FILE",
        default=None,
        help="YAML hyperparameter file (e.g. train/ppo_slot_iso_K3.yaml)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="override settings, dotted keys, YAML values "
        "(e.g. hyperparams.learning_rate=1e-4 aids.bonus=null n_games=32)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in RUN_DIR from its newest checkpoint up to --steps",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p  # fmt: skip


def load_trainer(algo: str):  # noqa: ANN201 - a trainer function
    """The trainer function of ``algo`` (imported on demand)."""
    import importlib

    module, func = TRAINERS[algo].split(":")
    return getattr(importlib.import_module(module), func)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    ns = parser.parse_args(argv)
    args = TrainArgs(
        algo=ns.algo, scenario=ns.scenario, agents=ns.agents, steps=ns.steps, seed=ns.seed,
        out=Path(ns.out), view=ns.view, critic=ns.critic, action_type=ns.action_type,
        hyperparams=ns.hyperparams, overrides=list(ns.overrides), resume=ns.resume,
        progress_bar=not ns.no_progress, argv=argv,
    )  # fmt: skip
    run = RunFolder(args.out)
    try:
        # import the trainer first: a framework's module may register its DEFAULTS on import
        trainer = load_trainer(args.algo)
        if args.algo not in DEFAULTS:
            raise ValueError(f"--algo {args.algo}: no defaults registered in settings.DEFAULTS")
        settings = resolve_settings(args)
        run.prepare(args.resume)
        if args.resume:
            saved = run.read_config()["settings"]
            if args.hyperparams is None and not args.overrides:
                # resume the saved run as it was, up to the new --steps
                settings = {**saved, "steps": args.steps}
            check_resume_settings(saved, settings)
            latest = run.latest_checkpoint()
            if latest is None:
                raise ValueError(f"--resume: {str(run.checkpoints)!r} holds no checkpoint")
            if latest[1] > args.steps:
                raise ValueError(
                    f"--resume: the newest checkpoint is at {latest[1]} game steps, beyond "
                    f"--steps {args.steps}; give --steps >= {latest[1]}"
                )
        run.write_config(settings, argv)
        return int(trainer(args, settings, run))
    except ValueError as exc:
        parser.exit(2, f"relay-train: error: {exc}\n")
    return 2


if __name__ == "__main__":
    sys.exit(main())
