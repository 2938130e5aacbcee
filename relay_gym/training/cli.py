"""``relay-train``: train a policy for the relay game into a run folder.

    relay-train --algo ALGO [--view slot|game] [--critic local|global] [--scenario S]
        [--agents K [K ...] | A-B] [--action-type discrete|continuous] [--steps N]
        [--seed SEED] --out RUN_DIR
        [--hyperparams FILE] [--set key=value ...] [--defaults tuned|base] [--resume]
        [--no-progress]

The algorithm picks the framework in the registry (:mod:`relay_gym.training.frameworks`);
everything else is shared and happens here, in this order:

1. the settings (:func:`relay_gym.training.loader.load_settings`: defaults table,
   ``--hyperparams``, options, ``--set``), or for ``--resume`` the saved ones with the
   command's changes refused (:func:`plan_resume`); the framework's own checks; the folder's
   state (:meth:`relay_gym.training.run.RunFolder.check_new`). Nothing is written before all
   of them pass (exit 2 with one line otherwise);
2. the folder's lock (one writer), ``config.yaml``;
3. the trainer, whose exit status is relay-train's (:mod:`relay_gym.training.monitor`). An
   error while training leaves ``status.json`` at ``failed`` with the message (exit 1, no
   traceback unless ``RELAY_TRAIN_TRACEBACK=1``); a second SIGINT leaves it ``interrupted`` at
   the newest checkpoint (exit 130).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from relay_gym.core.config import ACTION_TYPES, SCENARIOS
from relay_gym.training.frameworks import (
    algorithm_names,
    check_settings,
    framework_of,
    trainer_of,
)
from relay_gym.training.loader import load_settings
from relay_gym.training.monitor import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE
from relay_gym.training.run import CHECKPOINT_NAMES, RunFolder
from relay_gym.training.settings import (
    COMMAND_LINE_KEYS,
    DEFAULTS_CHOICES,
    RunSettings,
    TrainArgs,
    command_layers,
    merge_layers,
    settings_diff,
)


@dataclass(frozen=True)
class TrainOptions:
    """What a trainer gets besides the settings and the run folder."""

    resume: bool
    """Continue from the newest checkpoint that loads (else start at step 0)."""
    progress_bar: bool = True


@dataclass(frozen=True)
class Plan:
    """A checked command: the settings to train, the config.yaml to write, what to do with
    the folder."""

    settings: RunSettings
    config: dict[str, Any]
    resume: bool
    replace: bool = False
    """A new run replacing a run folder that never reached a checkpoint."""
    restart: bool = False
    """A resume of a run without checkpoint: start at step 0 with the saved settings."""


def build_parser() -> argparse.ArgumentParser:
    """relay-train's argument parser."""
    p = argparse.ArgumentParser(
        prog="relay-train",
        description="Train a policy for the relay game into a run folder: config.yaml, "
        "TensorBoard logs (tb/), checkpoints/, best and final models, status.json. Steps are "
        "game steps (one step of one game, all K drones), whatever the view. Exit status: 0 "
        "finished, 1 failed while training, 2 refused (nothing written), 130 interrupted.",
    )
    p.add_argument("--algo", required=True, choices=algorithm_names(), help="algorithm")
    p.add_argument(
        "--view",
        choices=["slot", "game"],
        default=None,
        help="slot: one policy shared by the drones; game: one centralized policy "
        "on the global state (default: the defaults table's, else slot)",
    )
    p.add_argument(
        "--critic",
        choices=["local", "global"],
        default=None,
        help="global: the value network sees the global state, the actor only the "
        "drone's observation (PPO/A2C, slot view; default: local)",
    )
    p.add_argument(
        "--scenario",
        choices=list(SCENARIOS),
        default=None,
        help="default: iso (--resume: the run's)",
    )
    p.add_argument(
        "--agents",
        nargs="+",
        default=None,
        metavar="K",
        help="drones K (default: 3; --resume: the run's); several K, as a list or a range "
        "A-B (e.g. 1 3 5 or 1-9), train one team-size-invariant policy on all of them "
        "(--algo set-mappo: its stages cycle the K in this order)",
    )
    p.add_argument(
        "--action-type",
        choices=list(ACTION_TYPES),
        default=None,
        help="default: discrete for ppo/a2c/mappo/ippo, continuous for sac/td3/maddpg/masac",
    )
    p.add_argument(
        "--steps",
        type=int,
        default=None,
        metavar="N",
        help="training length in game steps, in all (default: 100000; --resume: "
        "the run's, or a longer one)",
    )
    p.add_argument("--seed", type=int, default=None, help="seed (default: 0; --resume: the run's)")
    p.add_argument("--out", required=True, metavar="RUN_DIR", help="run folder")
    p.add_argument(
        "--hyperparams",
        metavar="FILE",
        default=None,
        help="YAML settings file (e.g. train/ppo_slot_iso_K3.yaml)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="extend",
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="override settings, dotted keys, YAML values "
        "(e.g. hyperparams.learning_rate=1e-4 aids.bonus=null n_games=32); may be repeated, "
        "later ones win",
    )
    p.add_argument(
        "--defaults",
        choices=DEFAULTS_CHOICES,
        default="tuned",
        help="the defaults table's entries a new run takes: tuned (every entry for the "
        "algorithm, scenario and K) or base (the algorithm's base entry alone: the first "
        "round's defaults, what the models of models/models.csv marked so were trained with); "
        "a new run only: --resume continues with the run's saved settings",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in RUN_DIR from its newest checkpoint, with its saved "
        "settings (a changed option is refused; --steps may grow)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p  # fmt: skip


def plan_new(args: TrainArgs, run: RunFolder) -> Plan:
    """Check a new run (settings, framework, folder) without writing anything."""
    settings, sources = load_settings(args)
    check_settings(settings)
    trainer_of(settings.algo)  # the framework imports
    run.check_writable()
    replace = run.check_new()
    fw = framework_of(settings.algo)
    config = run.new_config(settings, sources, args.argv, fw.name)
    config["tb_steps_per_game_step"] = fw.logged_steps_per_game_step(settings)
    return Plan(settings, config, resume=False, replace=replace)


def _show(value: Any) -> str:
    return repr(value)


def plan_resume(args: TrainArgs, run: RunFolder) -> Plan | None:
    """Check a ``--resume`` without writing anything: the saved settings, the command's
    options compared with them (any change but a longer ``--steps`` is refused, all changes
    named), the framework's checks. None when the run is finished and no longer ``--steps``
    is asked (nothing to do)."""
    if run.path.exists() and not run.path.is_dir():
        raise ValueError(f"--out {str(run.path)!r} is a file, not a run folder")
    doc = run.read_config()
    try:
        saved = RunSettings.from_dict(doc["settings"])
    except ValueError as exc:
        raise ValueError(f"{str(run.config_path)!r} is corrupt: {exc}") from None
    changes = []
    if args.algo != saved.algo:
        changes.append(("algo", saved.algo, args.algo))
    for key in COMMAND_LINE_KEYS[1:]:
        given = getattr(args, key)
        if key != "steps" and given is not None and given != getattr(saved, key):
            changes.append((key, getattr(saved, key), given))
    layers = command_layers(TrainArgs(**{**vars(args), "algo": saved.algo}))
    if layers:
        from relay_gym.training.settings import Layer

        merged, _ = merge_layers([Layer("config.yaml", saved.to_dict()), *layers])
        requested = RunSettings.from_dict(merged)
        changes += [c for c in settings_diff(saved, requested) if c[0] != "steps"]
    steps = saved.steps if args.steps is None else args.steps
    if steps < saved.steps:
        changes.append(("steps", saved.steps, steps))
    if changes:
        listed = ", ".join(f"{k} ({_show(a)} -> {_show(b)})" for k, a, b in changes)
        raise ValueError(
            f"--resume: the run in {str(run.path)!r} was started with other settings; the "
            f"command changes {listed}. A resumed run keeps its settings (only a longer --steps "
            "may be given); drop those options or use a new folder"
        )
    settings = saved if steps == saved.steps else saved.replace(steps=steps)
    check_settings(settings)
    trainer_of(settings.algo)
    if run.is_finished() and steps == saved.steps:
        print(f"relay-train: {run.path} is finished at {saved.steps} game steps; nothing to do "
              "(give a longer --steps to continue it)", file=sys.stderr)  # fmt: skip
        return None
    run.check_writable()
    doc = dict(doc)
    doc["settings"] = settings.to_dict()
    doc["resumes"] = [*list(doc.get("resumes") or []),
                      {"command": ["relay-train", *args.argv], "steps": steps}]  # fmt: skip
    return Plan(settings, doc, resume=True, restart=not run.has_checkpoint())


def _newest_checkpoint_steps(run: RunFolder) -> int:
    steps = [int(m.group(2)) for p in (run.checkpoints.iterdir() if run.checkpoints.is_dir()
             else []) if (m := CHECKPOINT_NAMES.match(p.name))]  # fmt: skip
    return max(steps, default=0)


def execute(plan: Plan, run: RunFolder, progress_bar: bool) -> int:
    """Lock the folder, write config.yaml, run the trainer; the exit status."""
    run.lock()
    try:
        if not plan.resume:
            if run.check_new():  # again, under the lock
                run.clear()
        elif plan.restart:
            print(f"relay-train: {run.path} has no checkpoint; restarting it from step 0 with "
                  "its saved settings", file=sys.stderr)  # fmt: skip
            for name in ("tb", "checkpoints"):
                import shutil

                shutil.rmtree(run.path / name, ignore_errors=True)
        run.remove_partial_files()
        run.prepare_dirs()
        run.write_config(plan.config)
        options = TrainOptions(resume=plan.resume and not plan.restart, progress_bar=progress_bar)
        trainer = trainer_of(plan.settings.algo)
        _set_torch_threads(plan.settings.threads)
        try:
            return int(trainer(plan.settings, run, options))
        except KeyboardInterrupt:
            steps = _newest_checkpoint_steps(run)
            best = run.status().get("best_eval_V")
            run.set_status("interrupted", steps, best_eval_V=best)
            print(f"\nrelay-train: stopped at once; the newest checkpoint is at {steps} game "
                  "steps; continue with --resume", file=sys.stderr)  # fmt: skip
            return EXIT_INTERRUPTED
        except Exception as exc:  # noqa: BLE001 - reported in one line, status failed
            if os.environ.get("RELAY_TRAIN_TRACEBACK"):
                traceback.print_exc()
            msg = f"{type(exc).__name__}: {exc}" if not isinstance(exc, ValueError) else str(exc)
            steps = _newest_checkpoint_steps(run)
            try:
                best = run.status().get("best_eval_V")
                run.set_status("failed", steps, best_eval_V=best, error=msg)
            except OSError:
                pass
            hint = ("continue with --resume" if steps else
                    "nothing was checkpointed: a rerun replaces the folder")  # fmt: skip
            print(f"relay-train: error while training: {msg} (newest checkpoint: {steps} game "
                  f"steps; {hint})", file=sys.stderr)  # fmt: skip
            return EXIT_FAILED
    finally:
        run.unlock()


def _set_torch_threads(threads: int) -> None:
    """Torch's intra-op threads for the trainer (the ``threads`` setting, default 1: small
    networks), whatever the framework: the one place relay-train sets them."""
    import torch

    torch.set_num_threads(threads)


#: The algorithms that train one policy on several K (``--agents`` with more than one K).
MULTI_K_ALGOS = ("set-mappo",)


def parse_agents(values: list[str] | None) -> list[int] | None:
    """The K of ``--agents``: integers >= 1 and ranges ``A-B`` (A <= B, both ends included),
    in the order given; None when not given. ``ValueError`` for anything else or a K twice."""
    if values is None:
        return None
    ks: list[int] = []
    for text in values:
        low, sep, high = text.partition("-")
        try:
            ends = (int(low), int(high)) if sep else (int(text), int(text))
        except ValueError:
            raise ValueError(
                f"--agents: got {text!r}; allowed: an integer >= 1 or a range A-B"
            ) from None
        if ends[0] < 1 or ends[1] < ends[0]:
            raise ValueError(f"--agents: got {text!r}; allowed: K >= 1, a range A-B with A <= B")
        ks += range(ends[0], ends[1] + 1)
    if len(set(ks)) != len(ks):
        raise ValueError(f"--agents: K given twice in {' '.join(values)!r}")
    return ks


def main(argv: list[str] | None = None) -> int:
    """relay-train; returns the exit status (usage errors exit 2 through ``SystemExit``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    ns = parser.parse_args(argv)
    try:
        ks = parse_agents(ns.agents)
    except ValueError as exc:
        parser.exit(EXIT_USAGE, f"relay-train: error: {exc}\n")
    if ks is not None and len(ks) > 1 and ns.algo not in MULTI_K_ALGOS:
        several, algos = " ".join(ns.agents), "/".join(MULTI_K_ALGOS)
        parser.exit(EXIT_USAGE, f"relay-train: error: --agents: several K ({several}) train one "
                    f"policy across team sizes: only --algo {algos}\n")  # fmt: skip
    args = TrainArgs(
        algo=ns.algo, scenario=ns.scenario, agents=None if ks is None else ks[0],
        stage_agents=ks if ks is not None and len(ks) > 1 else None,
        steps=ns.steps, seed=ns.seed,
        out=Path(ns.out), view=ns.view, critic=ns.critic, action_type=ns.action_type,
        hyperparams=ns.hyperparams, overrides=list(ns.overrides), defaults=ns.defaults,
        resume=ns.resume,
        progress_bar=not ns.no_progress, argv=argv,
    )  # fmt: skip
    run = RunFolder(args.out)
    try:
        plan = plan_resume(args, run) if args.resume else plan_new(args, run)
        if plan is None:
            return EXIT_OK
        return execute(plan, run, args.progress_bar)
    except (ValueError, OSError) as exc:
        msg = str(exc) if isinstance(exc, ValueError) else f"{exc.strerror}: {exc.filename}"
        parser.exit(EXIT_USAGE, f"relay-train: error: {msg}\n")
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
