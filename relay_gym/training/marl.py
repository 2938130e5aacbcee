"""Training with BenchMARL on the native TorchRL env: MAPPO, MADDPG, IPPO and MASAC for
``relay-train`` (needs the ``benchmarl`` extra).

``train_marl(args)`` takes the same :class:`relay_gym.training.settings.TrainArgs` as the SB3
trainer and runs one BenchMARL ``Experiment`` on
:class:`relay_gym.training.benchmarl_task.RelayTask` (the group ``"agents"``: K drones sharing
one actor; MAPPO, MADDPG and MASAC with a centralized critic on the global state, IPPO with a
local one). ``--steps`` counts frames (game steps): BenchMARL's ``max_n_frames``.

Settings (``RUN_DIR/config.yaml``; defaults in :data:`MARL_DEFAULTS`, shipped as
``relay_gym/training/conf/marl/<algo>.yaml``; ``--hyperparams FILE`` and ``--set`` override them)::

    n_games          games in the collector's batched env (BenchMARL's n_envs_per_worker)
    observation      local | maddpg (the paper's MADDPG view; MADDPG's default)
    action_type      discrete | continuous (MADDPG: continuous only)
    hyperparams:
      frames_per_batch   frames collected per iteration
      experiment: {...}  any BenchMARL ExperimentConfig field (lr, on_policy_n_minibatch_iters, ...)
      algorithm: {...}   any field of the algorithm's BenchMARL config (entropy_coef, ...)
      model: {...}       MlpConfig fields of actor and critic (num_cells: [128, 128])
    aids, eval, checkpoint_every   as for SB3 (relay_gym.training.settings)

Run folder (:class:`relay_gym.training.run.RunFolder`)::

    config.yaml, status.json, tb/            as for SB3
    checkpoints/checkpoint_<frames>.pt       BenchMARL's experiment state (for --resume)
    checkpoints/step_<frames>.pt             the actor at that checkpoint (+ .meta.json)
    best_model.pt, final_model.pt            the best actor by held-out V, the final actor
                                             (+ .meta.json; relay-eval --policy RUN_DIR)

TensorBoard scalars (x axis: frames): ``rollout/success_rate``, ``rollout/V_mean``,
``rollout/T_del_mean``, ``rollout/D_tot_mean``, ``rollout/ep_rew_mean`` (the learner's team
return, bonus included), ``train/<loss>``, ``train/shaping_on``, ``train/curriculum_progress``,
``time/fps``, and every ``eval.every`` frames ``eval/success_rate``, ``eval/V_mean``,
``eval/V_over_baseline``, ``eval/T_del_mean``, ``eval/D_tot_mean`` on the held-out states
(:class:`relay_gym.training.heldout.HeldoutEvaluation`, the harness's rollout, C_time 1.5).

``--resume`` reloads the newest BenchMARL checkpoint (losses, optimizers, collector, frame and
iteration counters) and continues to ``--steps`` frames; the aids' schedules follow the frame
count. Off-policy replay buffers are left out of checkpoints by default
(``hyperparams.experiment.exclude_buffer_from_checkpoint``), so a resumed MADDPG / MASAC run
starts with an empty buffer. SIGINT / SIGTERM: the iteration in progress finishes its training,
a checkpoint is written, and the run exits with status "interrupted".
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import functools
import re
import sys
import time
import warnings
from collections import deque
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from relay_gym.training.settings import DEFAULTS, TrainArgs

#: The BenchMARL algorithms relay-train offers.
MARL_ALGOS = ("mappo", "maddpg", "ippo", "masac")
#: Folder of the shipped per-algorithm defaults.
MARL_CONF = Path(__file__).parent / "conf" / "marl"
_CKPT = re.compile(r"^checkpoint_(\d+)\.pt$")
#: Exit status of an interrupted run (as SB3's trainer).
INTERRUPTED = 130


def _load_defaults() -> dict[str, dict[str, Any]]:
    out = {}
    for algo in MARL_ALGOS:
        data = yaml.safe_load((MARL_CONF / f"{algo}.yaml").read_text()) or {}
        data.pop("comment", None)
        out[algo] = data
    return out


#: Per-algorithm defaults (the shipped YAML files), merged over the common ones.
MARL_DEFAULTS: dict[str, dict[str, Any]] = _load_defaults()


def register_defaults() -> None:
    """Make the MARL algorithms known to :func:`relay_gym.training.settings.resolve_settings`."""
    for algo, data in MARL_DEFAULTS.items():
        DEFAULTS.setdefault(algo, copy.deepcopy(data))


register_defaults()


class StopRequested(KeyboardInterrupt):
    """Raised inside the BenchMARL loop when SIGINT / SIGTERM asked the run to stop (a
    KeyboardInterrupt, so BenchMARL closes as it does on Ctrl-C)."""


# ---------------------------------------------------------------------------- configs
def _algorithm_config(algo: str, overrides: dict[str, Any]) -> Any:
    from benchmarl.algorithms import IppoConfig, MaddpgConfig, MappoConfig, MasacConfig

    cls = {"mappo": MappoConfig, "maddpg": MaddpgConfig, "ippo": IppoConfig,
           "masac": MasacConfig}[algo]  # fmt: skip
    cfg = cls.get_from_yaml()
    return _replace(cfg, overrides, f"hyperparams.algorithm ({algo})")


def _replace(cfg: Any, overrides: dict[str, Any], where: str) -> Any:
    names = {f.name for f in dataclasses.fields(cfg)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown}; allowed: {', '.join(sorted(names))}")
    return dataclasses.replace(cfg, **overrides)


def _model_config(overrides: dict[str, Any]) -> Any:
    from benchmarl.models.mlp import MlpConfig

    overrides = dict(overrides)
    if "num_cells" in overrides:
        overrides["num_cells"] = list(overrides["num_cells"])
    return _replace(MlpConfig.get_from_yaml(), overrides, "hyperparams.model")


def experiment_config(settings: dict[str, Any], run_dir: Path, on_policy: bool) -> Any:
    """BenchMARL's ExperimentConfig for a run's settings (frames, batch, checkpoints, folder)."""
    from benchmarl.experiment import ExperimentConfig

    hp = settings["hyperparams"]
    batch = int(hp.get("frames_per_batch", 6000))
    every = int(settings["checkpoint_every"])
    every = max(batch, -(-every // batch) * batch)  # a multiple of the batch (BenchMARL's rule)
    forced = {
        "loggers": [],
        "create_json": False,
        "evaluation": False,
        "render": False,
        "save_folder": str(run_dir),
        "max_n_frames": int(settings["steps"]),
        "max_n_iters": None,
        "checkpoint_interval": every,
        "checkpoint_at_end": True,
        "keep_checkpoints_num": 2,
        "evaluation_episodes": 1,
        "prefer_continuous_actions": settings["action_type"] == "continuous",
        "on_policy_collected_frames_per_batch": batch,
        "off_policy_collected_frames_per_batch": batch,
        "on_policy_n_envs_per_worker": int(settings["n_games"]),
        "off_policy_n_envs_per_worker": int(settings["n_games"]),
        "exclude_buffer_from_checkpoint": True,
        "sampling_device": "cpu",
        "train_device": "cpu",
        "buffer_device": "cpu",
        "gamma": 0.99,
    }
    cfg = dataclasses.replace(ExperimentConfig.get_from_yaml(), **forced)
    cfg = _replace(cfg, dict(hp.get("experiment", {})), "hyperparams.experiment")
    if cfg.on_policy_minibatch_size > batch:
        cfg = dataclasses.replace(cfg, on_policy_minibatch_size=batch)
    return cfg


def make_task(settings: dict[str, Any]) -> Any:
    """The BenchMARL relay task of a run (scenario, K, training horizon, observation, aids)."""
    from relay_gym.training.benchmarl_task import RelayTask

    task_enum = RelayTask[settings["scenario"].upper().replace("-", "_")]
    config = {
        "n_agents": int(settings["agents"]),
        "horizon_factor": float(settings.get("horizon_factor", 1.0)),
        "observation": settings["observation"],
        "aids": settings["aids"],
    }
    return task_enum.get_task(config=config)


def check_marl_settings(settings: dict[str, Any]) -> None:
    """``ValueError`` for settings a BenchMARL run cannot take."""
    algo = settings["algo"]
    if settings["observation"] not in ("local", "maddpg"):
        raise ValueError(
            f"observation: got {settings['observation']!r}; the TorchRL agents observe 'local' "
            "or 'maddpg' (the global state is the critics' separate input)"
        )
    if algo == "maddpg" and settings["action_type"] != "continuous":
        raise ValueError("--action-type: maddpg needs continuous actions (BenchMARL's MADDPG)")
    if settings.get("view", "slot") != "slot" or settings.get("critic", "local") != "local":
        raise ValueError(
            f"--view / --critic are SB3 options; {algo} has its own critic "
            "(centralized for mappo, maddpg, masac; local for ippo)"
        )
    hp = settings["hyperparams"]
    unknown = sorted(set(hp) - {"frames_per_batch", "experiment", "algorithm", "model"})
    if unknown:
        raise ValueError(
            f"hyperparams: unknown keys {unknown} for {algo}; allowed: frames_per_batch, "
            "experiment, algorithm, model"
        )


# ---------------------------------------------------------------------------- the run
def _experiment_class() -> type:
    from benchmarl.experiment import Experiment

    class RunExperiment(Experiment):
        """A BenchMARL Experiment that lives in a relay-train run folder (no name of its own)
        and exports the actor at each checkpoint."""

        def __init__(self, *args: Any, run_dir: Path, on_checkpoint: Any, **kwargs: Any):
            self._run_dir = Path(run_dir)
            self._on_checkpoint = on_checkpoint
            super().__init__(*args, **kwargs)

        def _setup_name(self) -> None:
            self.algorithm_name = self.algorithm_config.associated_class().__name__.lower()
            self.model_name = self.model_config.associated_class().__name__.lower()
            self.critic_model_name = self.critic_model_config.associated_class().__name__.lower()
            self.environment_name = self.task.env_name().lower()
            self.task_name = self.task.name.lower()
            self._checkpointed_files = deque([])
            self.name = self._run_dir.name
            self.folder_name = self._run_dir
            self.folder_name.mkdir(parents=True, exist_ok=True)

        def _save_experiment(self) -> None:
            super()._save_experiment()
            self._on_checkpoint(self)

    return RunExperiment


def latest_experiment_checkpoint(run_dir: Path) -> tuple[Path, int] | None:
    """(path, frames) of the newest BenchMARL checkpoint of a run folder, or None."""
    found = []
    folder = Path(run_dir) / "checkpoints"
    if folder.is_dir():
        for p in folder.iterdir():
            m = _CKPT.match(p.name)
            if m:
                found.append((int(m.group(1)), p))
    if not found:
        return None
    frames, path = max(found)
    return path, frames


def _group_actor(experiment: Any) -> Any:
    from relay_gym.envs.torchrl_env import GROUP

    return experiment.group_policies[GROUP]


def train(args: TrainArgs, settings: dict[str, Any], run: Any) -> int:
    """relay-train's trainer for mappo, maddpg, ippo, masac (BenchMARL): train (or resume with
    ``args.resume``) the run of ``settings`` in ``run`` (a prepared
    :class:`relay_gym.training.run.RunFolder`); returns the exit status (130 if interrupted)."""
    import torch

    from relay_gym.evaluation.torch_models import save_torch_actor
    from relay_gym.training.heldout import HeldoutEvaluation
    from relay_gym.training.run import GracefulStop

    if args.algo not in MARL_ALGOS:
        raise ValueError(f"train: --algo {args.algo!r}; allowed: {', '.join(MARL_ALGOS)}")
    check_marl_settings(settings)
    torch.set_num_threads(1)  # small networks: threads only contend on a shared machine
    restore = None
    if args.resume:
        found = latest_experiment_checkpoint(run.path)
        if found is None:
            raise ValueError(f"--resume: {str(run.checkpoints)!r} holds no BenchMARL checkpoint")
        restore = found[0]  # at --steps already (cut off before the export): no iteration runs
        print(f"relay-train: resuming {run.path} from {restore.name} ({found[1]} frames)",
              file=sys.stderr)  # fmt: skip

    task = make_task(settings)

    algo_cfg = _algorithm_config(args.algo, dict(settings["hyperparams"].get("algorithm", {})))
    exp_cfg = experiment_config(settings, run.path, algo_cfg.on_policy())
    if restore is not None:
        exp_cfg = dataclasses.replace(exp_cfg, restore_file=str(restore))
    model_cfg = _model_config(dict(settings["hyperparams"].get("model", {})))
    from relay_gym.training.benchmarl_task import task_game

    game, observation, aids = task_game(task.name, dict(task.config))
    action_type = settings["action_type"]
    ev = settings["eval"]
    heldout = HeldoutEvaluation(game, ev["n_states"], ev["seed"]) if ev["n_states"] > 0 else None

    def export(experiment: Any, path: Path, **extra: Any) -> Path:
        return save_torch_actor(
            _group_actor(experiment), path, config=game, algorithm=args.algo,
            observation=observation, action_type=action_type,
            extra={"frames": int(experiment.total_frames), "seed": int(settings["seed"]),
                   "run": str(run.path), **extra},
        )  # fmt: skip

    def on_checkpoint(experiment: Any) -> None:
        export(experiment, run.checkpoints / f"step_{int(experiment.total_frames):012d}.pt")
        run.set_status("running", experiment.total_frames)

    stop = GracefulStop()
    callback = _make_callback(run, settings, heldout, export, stop, game)
    experiment = _experiment_class()(
        task=task,
        algorithm_config=algo_cfg,
        model_config=model_cfg,
        critic_model_config=copy.deepcopy(model_cfg),
        seed=int(settings["seed"]),
        config=exp_cfg,
        callbacks=[callback],
        run_dir=run.path,
        on_checkpoint=on_checkpoint,
    )
    callback.start(experiment, enabled_bar=args.progress_bar)
    run.set_status("running", experiment.total_frames)
    interrupted = False
    with stop, _quiet_benchmarl_bar(), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="SyncDataCollector has been deprecated")
        warnings.filterwarnings("ignore", message="No episode terminated this iteration")
        try:
            experiment.run()
        except StopRequested:
            interrupted = True
    if interrupted:  # the callback wrote the checkpoint before BenchMARL closed its collector
        callback.close()
        run.set_status("interrupted", experiment.total_frames)
        print(f"relay-train: interrupted at {experiment.total_frames} frames; continue with "
              "--resume", file=sys.stderr)  # fmt: skip
        return INTERRUPTED
    final = export(experiment, run.path / "final_model.pt")
    if callback.best_V is None:  # no evaluation ran: the final actor is the best one known
        export(experiment, run.path / "best_model.pt")
    callback.close()
    run.set_status("finished", experiment.total_frames)
    print(f"relay-train: finished {experiment.total_frames} frames; final actor {final}",
          file=sys.stderr)  # fmt: skip
    return 0


def _make_callback(*args: Any) -> Any:
    """The run's BenchMARL Callback: TensorBoard scalars, training progress for the aids,
    held-out evaluation, progress bar and the stop request (the class is defined here so that
    BenchMARL is imported only when a MARL run starts)."""
    from benchmarl.experiment.callback import Callback

    from relay_gym.training.aids import TrainingAids
    from relay_gym.training.run import StepBar

    class RelayCallback(Callback):
        def __init__(self, run, settings, heldout, export, stop, game):  # noqa: ANN001
            super().__init__()
            self.run, self.settings, self.heldout = run, settings, heldout
            self.export, self.stop, self.game = export, stop, game
            self.steps = int(settings["steps"])
            self.aids = TrainingAids.from_dict(settings["aids"])
            self.eval_every = int(settings["eval"]["every"])
            self.best_V: float | None = None
            self.writer = None
            self.bar = None
            self._t = time.perf_counter()
            self._frames_at_t = 0

        # ---------------------------------------------------------- life cycle
        def start(self, experiment: Any, enabled_bar: bool) -> None:
            from torch.utils.tensorboard import SummaryWriter

            frames = int(experiment.total_frames)
            # events logged after the checkpoint (by a run cut off later) are dropped
            purge = frames + 1 if frames else None
            self.writer = SummaryWriter(str(self.run.tb), purge_step=purge)
            self.bar = StepBar(self.steps, frames, enabled_bar)
            self._frames_at_t = frames
            self._set_progress(experiment, frames)
            best = self.run.path / "best_model.meta.json"
            if best.exists():
                import json

                self.best_V = json.loads(best.read_text())["extra"].get("eval_V_mean")

        def close(self) -> None:
            if self.writer is not None:
                self.writer.close()
            if self.bar is not None:
                self.bar.close()

        def _set_progress(self, experiment: Any, frames: int) -> None:
            progress = min(1.0, frames / self.steps)
            for env in experiment.task.envs():
                env.progress = progress
            self.progress = progress

        # ---------------------------------------------------------- BenchMARL hooks
        def on_batch_collected(self, batch: Any) -> None:
            from relay_gym.envs.torchrl_env import GROUP, episode_metrics_of
            from relay_gym.training.benchmarl_task import LOGGED

            exp = self.experiment
            frames = int(exp.total_frames)
            w = self.writer
            metrics = episode_metrics_of(batch)
            if metrics["V"].numel():
                for name, label in LOGGED.items():
                    w.add_scalar(f"rollout/{label}", metrics[name].float().mean().item(),
                                 frames)  # fmt: skip
                key = ("next", GROUP, "episode_reward")
                if key in batch.keys(True, True):
                    done = batch.get(("next", "done")).squeeze(-1)
                    ret = batch.get(key)[done].mean().item()
                    w.add_scalar("rollout/ep_rew_mean", ret, frames)
            # the aids' state while this batch was collected (as the SB3 trainer logs it)
            bonus, cur, p = self.aids.bonus, self.aids.curriculum, self.progress
            w.add_scalar("train/shaping_on", float(bonus is not None and bonus.active(p)),
                         frames)  # fmt: skip
            cur_p = 1.0 if cur is None or cur.share == 0 else min(p / cur.share, 1.0)
            w.add_scalar("train/curriculum_progress", cur_p, frames)
            # the next batch is collected at the new progress
            self._set_progress(exp, frames)

        def on_train_end(self, training_td: Any, group: str) -> None:
            exp = self.experiment
            frames = int(exp.total_frames)
            w = self.writer
            for key in training_td.keys():
                if key.startswith("loss") or key in ("entropy", "alpha", "grad_norm"):
                    w.add_scalar(f"train/{key}", training_td.get(key).float().mean().item(),
                                 frames)  # fmt: skip
            now = time.perf_counter()
            fps = (frames - self._frames_at_t) / max(now - self._t, 1e-9)
            self._t, self._frames_at_t = now, frames
            w.add_scalar("time/fps", fps, frames)
            batch = exp.config.collected_frames_per_batch(exp.on_policy)
            crossed = frames // self.eval_every != (frames - batch) // self.eval_every
            if self.heldout is not None and (crossed or frames >= self.steps):
                self.evaluate(exp, frames)
            self.bar.update_to(frames)
            if self.stop.requested:
                # this iteration has trained in full: checkpoint it as BenchMARL would at
                # its end (its iteration counter is bumped only after this hook)
                exp.n_iters_performed += 1
                exp._save_experiment()
                raise StopRequested

        def evaluate(self, exp: Any, frames: int) -> None:
            from relay_gym.evaluation.torch_models import TorchActorPolicy

            meta = {"n_agents": self.game.n_agents, "scenario": self.game.scenario,
                    "observation": self.settings["observation"], "view": "agent",
                    "action_type": self.settings["action_type"]}  # fmt: skip
            actor = _group_actor(exp)
            policy = TorchActorPolicy(actor, meta, self.heldout.config)
            result = self.heldout.evaluate(policy)
            for name, value in result.items():
                self.writer.add_scalar(f"eval/{name}", value, frames)
            self.writer.flush()
            if self.best_V is None or result["V_mean"] > self.best_V:
                self.best_V = result["V_mean"]
                self.export(exp, self.run.path / "best_model.pt",
                            eval_V_mean=result["V_mean"],
                            eval_success_rate=result["success_rate"])  # fmt: skip

    return RelayCallback(*args)


@contextlib.contextmanager
def _quiet_benchmarl_bar() -> Iterator[None]:
    """BenchMARL's own tqdm bar (in iterations) off: relay-train shows its bar in frames."""
    import benchmarl.experiment.experiment as module

    old = module.tqdm
    module.tqdm = functools.partial(old, disable=True)
    try:
        yield
    finally:
        module.tqdm = old
