"""``relay-train``: train a policy for the relay game into a run folder.

    relay-train --algo ALGO [--view slot|game] [--critic local|global] [--scenario S]
        [--agents K [K ...] | A-B] [--action-type discrete|continuous] [--steps N]
        [--seed SEED] --out RUN_DIR [--warm-start planner|baseline]
        [--device auto|cpu|cuda|cuda:N] [--hyperparams FILE] [--set key=value ...]
        [--defaults tuned|base] [--resume] [--no-progress]

Options that take one value may be given once (a repeat is refused); ``--agents`` and
``--set`` add to their earlier uses.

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

import os
import sys
import traceback
from dataclasses import dataclass
from typing import Any

from relay_gym.training.cli_parser import build_parser, parse_agents, train_args

__all__ = ["build_parser", "main", "parse_agents", "plan_new", "plan_resume", "resolve_command"]
from relay_gym.training.frameworks import check_settings, framework_of, trainer_of
from relay_gym.training.loader import (
    Layer,
    TrainArgs,
    check_warm_start_option,
    command_layers,
    load_settings,
    merge_layers,
    recipe_record,
    settings_diff,
)
from relay_gym.training.monitor import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE
from relay_gym.training.run import CHECKPOINT_NAMES, RunFolder
from relay_gym.training.settings import COMMAND_LINE_KEYS, RunSettings, resolve_device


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


def plan_new(args: TrainArgs, run: RunFolder) -> Plan:
    """Check a new run (settings, framework, folder) without writing anything."""
    settings, sources = load_settings(args)
    check_settings(settings)
    trainer_of(settings.algo)  # the framework imports
    run.check_writable()
    replace = run.check_new()
    fw = framework_of(settings.algo)
    config = run.new_config(settings, sources, args.argv, fw.name)
    config["recipe"] = recipe_record(settings, sources)
    config["tb_steps_per_game_step"] = 1  # the lifecycle's TensorBoard counts game steps
    return Plan(settings, config, resume=False, replace=replace)


def _show(value: Any) -> str:
    return repr(value)


def plan_resume(args: TrainArgs, run: RunFolder) -> Plan | None:
    """Check a ``--resume`` without writing anything: the saved settings, the command's
    options compared with them (any change but a longer ``--steps`` or another ``--device`` is
    refused, all changes named), the device (resolved again: it must be present), the
    framework's checks. None when the run is finished and no longer ``--steps``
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
    layers = command_layers(TrainArgs(**{**vars(args), "algo": saved.algo, "device": None}))
    if layers:
        merged, _ = merge_layers([Layer("config.yaml", saved.to_dict()), *layers])
        requested = RunSettings.from_dict(merged)
        changes += [c for c in settings_diff(saved, requested) if c[0] != "steps"]
    if args.warm_start is not None:
        check_warm_start_option(saved.algo, args.warm_start)
        had = None if saved.warm_start is None else saved.warm_start.expert
        if had != args.warm_start:
            changes.append(("--warm-start", had or "none (from scratch)", args.warm_start))
    steps = saved.steps if args.steps is None else args.steps
    if steps < saved.steps:
        changes.append(("steps", saved.steps, steps))
    if changes:
        listed = ", ".join(f"{k} ({_show(a)} -> {_show(b)})" for k, a, b in changes)
        raise ValueError(
            f"--resume: the run in {str(run.path)!r} was started with other settings; the "
            f"command changes {listed}. A resumed run keeps its settings (only a longer --steps "
            "or another --device may be given); drop those options or use a new folder"
        )
    device = resolve_device(args.device if args.device is not None else saved.device)
    settings = saved.replace(steps=steps, device=device)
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
                      {"command": ["relay-train", *args.argv], "steps": steps,
                       "device": device}]  # fmt: skip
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


def resolve_command(argv: list[str]) -> RunSettings:
    """The settings a new run of ``relay-train ARGV`` would train with, resolved and checked by
    the registry (not by the framework; nothing is written or trained). ``ValueError`` for a
    command relay-train would refuse; argparse's ``SystemExit`` for a malformed one."""
    args = train_args(build_parser().parse_args(argv), argv)
    settings, _ = load_settings(args)
    return settings


def main(argv: list[str] | None = None) -> int:
    """relay-train; returns the exit status (usage errors exit 2 through ``SystemExit``)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    ns = parser.parse_args(argv)
    try:
        args = train_args(ns, argv)
    except ValueError as exc:
        parser.exit(EXIT_USAGE, f"relay-train: error: {exc}\n")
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
