"""Training with BenchMARL on the native TorchRL env: MAPPO, MADDPG, IPPO and MASAC for
``relay-train`` (needs the ``benchmarl`` extra).

:func:`train` runs one BenchMARL ``Experiment`` on
:class:`relay_gym.training.benchmarl_task.RelayTask` (the group ``"agents"``: K drones sharing
one actor; MAPPO, MADDPG and MASAC with a centralized critic on the global state, IPPO with a
local one). ``--steps`` counts frames (game steps): BenchMARL's ``max_n_frames``. The training
game is the scenario with K drones at C_time ``settings.horizon_factor``.

Settings (:class:`relay_gym.training.settings.RunSettings`; defaults in the shipped table
``relay_gym/training/conf/defaults.yaml``)::

    n_games          games in the collector's batched env (BenchMARL's n_envs_per_worker)
    observation      local | maddpg (the paper's MADDPG view; MADDPG's default)
    action_type      discrete | continuous (MADDPG: continuous only)
    warm_start       null, or {expert, n_states, epochs, batch_size, learning_rate, log_std}:
                     MAPPO and IPPO with continuous actions only. Before the first batch of a
                     new run the actor and critic imitate the expert's training episodes
                     (:mod:`relay_gym.training.marl_warm_start`; the actor's scale goes to
                     exp(log_std)), the imitated actor is evaluated at frame 0 and checkpointed
    hyperparams:
      frames_per_batch   frames collected per iteration
      experiment: {...}  BenchMARL ExperimentConfig fields (lr, gamma, on_policy_n_minibatch_iters,
                         ...) but those relay-train sets itself (:data:`FORCED_EXPERIMENT`)
      algorithm: {...}   fields of the algorithm's BenchMARL config (entropy_coef, ...)
      model: {...}       MlpConfig fields of actor and critic (num_cells: [128, 128])

Values are checked against the fields' declared types (a string for a float field is refused;
``1e-4`` is a float) before the run folder is touched (:func:`check`).

Run folder (:class:`relay_gym.training.run.RunFolder`)::

    config.yaml, status.json, tb/            as for SB3
    checkpoints/checkpoint_<frames>.pt       BenchMARL's experiment state (for --resume), the
                                             newest two kept, written atomically
    checkpoints/step_<frames>.pt             the actor at that checkpoint (+ .meta.json)
    best_model.pt, final_model.pt            the best actor by held-out V, the final actor
                                             (+ .meta.json; relay-eval --policy RUN_DIR)

TensorBoard scalars (x axis: frames): ``rollout/success_rate``, ``rollout/V_mean``,
``rollout/T_del_mean``, ``rollout/D_tot_mean``, ``rollout/ep_rew_mean`` (the learner's team
return, bonus included), ``train/<loss>``, ``train/shaping_on``, ``train/curriculum_progress``,
``time/fps``, ``warm_start/actor_loss``, ``warm_start/scale_loss`` and
``warm_start/critic_loss`` (per imitation epoch), and every ``eval.every`` frames
``eval/success_rate``, ``eval/V_mean``, ``eval/V_over_baseline``, ``eval/T_del_mean``,
``eval/D_tot_mean`` on the held-out states, with the actor's ``actor/entropy``,
``actor/p_stay_mean``, ``actor/p_stay_std`` and ``actor/state_dependence`` there
(:mod:`relay_gym.training.actor_diagnostics`: a collapsed or state-independent actor shows as
P(stay) with no spread). With ``hyperparams.algorithm`` ``entropy_decay: f`` (and optionally
``entropy_floor``), MAPPO's and IPPO's entropy coefficient is multiplied by f after every
collected batch (:mod:`relay_gym.training.entropy_schedule`; the paper's 0.2 x 0.995), logged
as ``train/entropy_coef``; the checkpoints carry it.

``--resume`` reloads the newest BenchMARL checkpoint that loads (losses, optimizers, collector,
frame and iteration counters; broken ones are set aside and named), purges the TensorBoard
events logged after it and continues to ``--steps`` frames; the aids' schedules follow the
frame count. Off-policy replay buffers are left out of checkpoints, so a resumed MADDPG / MASAC
run starts with an empty buffer. SIGINT / SIGTERM: the iteration in progress finishes its
training, a checkpoint is written, and the run exits with status "interrupted"; during the warm
start, the imitation finishes and the run stops at its frame-0 checkpoint.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import functools
import os
import sys
import time
import warnings
from collections import deque
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import torch
from benchmarl.experiment import Experiment
from benchmarl.experiment.callback import Callback

from relay_gym.training.entropy_schedule import EntropyDecay, decay_entropy
from relay_gym.training.monitor import RunMonitor
from relay_gym.training.run import GracefulStop, RunFolder, StepBar, iter_loadable
from relay_gym.training.settings import RunSettings

#: The BenchMARL algorithms relay-train offers.
MARL_ALGOS = ("mappo", "maddpg", "ippo", "masac")
#: Keys of ``hyperparams``.
HYPERPARAM_KEYS = ("frames_per_batch", "experiment", "algorithm", "model")
#: ExperimentConfig fields relay-train sets from the settings (not overridable).
FORCED_EXPERIMENT = ("loggers", "create_json", "evaluation", "render", "save_folder",
                     "max_n_frames", "max_n_iters", "checkpoint_interval", "checkpoint_at_end",
                     "keep_checkpoints_num", "evaluation_episodes", "prefer_continuous_actions",
                     "on_policy_collected_frames_per_batch",
                     "off_policy_collected_frames_per_batch", "on_policy_n_envs_per_worker",
                     "off_policy_n_envs_per_worker", "exclude_buffer_from_checkpoint",
                     "sampling_device", "train_device", "buffer_device",
                     "restore_file")  # fmt: skip


class StopRequested(KeyboardInterrupt):
    """Raised inside the BenchMARL loop when SIGINT / SIGTERM asked the run to stop (a
    KeyboardInterrupt, so BenchMARL closes as it does on Ctrl-C)."""


# ---------------------------------------------------------------------------- configs
def _type_name(declared: Any) -> str:
    name = declared if isinstance(declared, str) else getattr(declared, "__name__", None)
    if name is None or not isinstance(declared, (str, type)):
        name = str(declared)
    return name.replace("typing.", "").replace(" ", "")


def _coerce(where: str, declared: Any, value: Any) -> Any:
    """``value`` checked against a dataclass field's declared type (numbers, bools, strings,
    lists of ints and their Optional forms); other types pass as they are."""
    t = _type_name(declared)
    optional = t.startswith("Optional[") and t.endswith("]")
    if optional:
        if value is None:
            return None
        t = t[len("Optional[") : -1]
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if t == "float":
        if not number:
            raise ValueError(f"{where}: got {value!r}; expected a number")
        return float(value)
    if t == "int":
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, int) or isinstance(value, bool):
            raise ValueError(f"{where}: got {value!r}; expected an integer")
        return value
    if t == "bool":
        if not isinstance(value, bool):
            raise ValueError(f"{where}: got {value!r}; expected true or false")
        return value
    if t == "str":
        if not isinstance(value, str):
            raise ValueError(f"{where}: got {value!r}; expected a string")
        return value
    if t in ("Sequence[int]", "List[int]"):
        if not isinstance(value, (list, tuple)) or not all(
            isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in value
        ):
            raise ValueError(f"{where}: got {value!r}; expected a list of positive integers")
        return list(value)
    return value


def _replace(cfg: Any, overrides: Any, where: str, forced: tuple[str, ...] = ()) -> Any:
    if not isinstance(overrides, Mapping):
        raise ValueError(f"{where}: got {overrides!r}; expected a mapping")
    fields = {f.name: f for f in dataclasses.fields(cfg)}
    unknown = sorted(set(overrides) - set(fields))
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown}; allowed: {', '.join(sorted(fields))}")
    fixed = sorted(set(overrides) & set(forced))
    if fixed:
        raise ValueError(
            f"{where}: {fixed} are set by relay-train (--steps, n_games, checkpoint_every, "
            "hyperparams.frames_per_batch, the run folder)"
        )
    values = {k: _coerce(f"{where}.{k}", fields[k].type, v) for k, v in overrides.items()}
    try:
        return dataclasses.replace(cfg, **values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None


#: ``hyperparams.algorithm`` keys that relay-train reads itself (the entropy schedule of
#: :mod:`relay_gym.training.entropy_schedule`) instead of passing them to BenchMARL's config.
SCHEDULE_KEYS = ("entropy_decay", "entropy_floor")
#: Algorithms whose loss has an entropy coefficient to schedule.
ENTROPY_ALGOS = ("mappo", "ippo")


def entropy_schedule(algo: str, overrides: Any) -> EntropyDecay | None:
    """The per-batch entropy decay named in ``hyperparams.algorithm`` (None: constant);
    ``ValueError`` for a bad one or for an algorithm without an entropy coefficient."""
    options = dict(overrides or {})
    schedule = EntropyDecay.from_algorithm(options)
    if schedule is None and "entropy_floor" in options:
        raise ValueError("hyperparams.algorithm.entropy_floor: only with entropy_decay")
    if schedule is not None and algo not in ENTROPY_ALGOS:
        raise ValueError(
            f"hyperparams.algorithm.entropy_decay: {algo} has no entropy coefficient to decay "
            f"(only {', '.join(ENTROPY_ALGOS)})"
        )
    return schedule


def _algorithm_config(algo: str, overrides: Any) -> Any:
    from benchmarl.algorithms import IppoConfig, MaddpgConfig, MappoConfig, MasacConfig

    cls = {"mappo": MappoConfig, "maddpg": MaddpgConfig, "ippo": IppoConfig,
           "masac": MasacConfig}[algo]  # fmt: skip
    entropy_schedule(algo, overrides)
    fields = {k: v for k, v in dict(overrides or {}).items() if k not in SCHEDULE_KEYS}
    return _replace(cls.get_from_yaml(), fields, "hyperparams.algorithm")


def _model_config(overrides: Any) -> Any:
    from benchmarl.models.mlp import MlpConfig

    return _replace(MlpConfig.get_from_yaml(), overrides, "hyperparams.model")


def frames_per_batch(settings: RunSettings) -> int:
    """Frames collected per iteration (``hyperparams.frames_per_batch``, default 6000)."""
    from relay_gym.training.settings import as_int

    return as_int("hyperparams.frames_per_batch",
                  settings.hyperparams.get("frames_per_batch", 6000), 1)  # fmt: skip


def experiment_config(settings: RunSettings, run_dir: Path) -> Any:
    """BenchMARL's ExperimentConfig for a run's settings (frames, batch, checkpoints, folder;
    ``hyperparams.experiment`` for the rest, ``gamma`` included)."""
    from benchmarl.experiment import ExperimentConfig

    batch = frames_per_batch(settings)
    every = settings.checkpoint_every
    every = max(batch, -(-every // batch) * batch)  # a multiple of the batch (BenchMARL's rule)
    forced = {
        "loggers": [], "create_json": False, "evaluation": False, "render": False,
        "save_folder": str(run_dir), "max_n_frames": settings.steps, "max_n_iters": None,
        "checkpoint_interval": every, "checkpoint_at_end": True, "keep_checkpoints_num": 2,
        "evaluation_episodes": 1,
        "prefer_continuous_actions": settings.action_type == "continuous",
        "on_policy_collected_frames_per_batch": batch,
        "off_policy_collected_frames_per_batch": batch,
        "on_policy_n_envs_per_worker": settings.n_games,
        "off_policy_n_envs_per_worker": settings.n_games,
        "exclude_buffer_from_checkpoint": True,
        "sampling_device": "cpu", "train_device": "cpu", "buffer_device": "cpu",
    }  # fmt: skip
    cfg = dataclasses.replace(ExperimentConfig.get_from_yaml(), **forced)
    cfg = _replace(cfg, settings.hyperparams.get("experiment") or {}, "hyperparams.experiment",
                   FORCED_EXPERIMENT)  # fmt: skip
    if cfg.on_policy_minibatch_size > batch:
        cfg = dataclasses.replace(cfg, on_policy_minibatch_size=batch)
    return cfg


def make_task(settings: RunSettings) -> Any:
    """The BenchMARL relay task of a run (scenario, K, training horizon, observation, aids)."""
    from relay_gym.training.benchmarl_task import RelayTask

    task_enum = RelayTask[settings.scenario.upper().replace("-", "_")]
    config = {"n_agents": settings.agents, "horizon_factor": settings.horizon_factor,
              "observation": settings.observation, "aids": settings.aids.as_dict()}  # fmt: skip
    return task_enum.get_task(config=config)


def experiment_parts(settings: RunSettings, run_dir: Path) -> dict[str, Any]:
    """The keyword arguments of the BenchMARL ``Experiment`` of a run (task, algorithm, actor
    and critic models, seed, experiment config with its folder ``run_dir``)."""
    hp = settings.hyperparams_copy()
    model_cfg = _model_config(hp.get("model") or {})
    return {
        "task": make_task(settings),
        "algorithm_config": _algorithm_config(settings.algo, hp.get("algorithm") or {}),
        "model_config": model_cfg,
        "critic_model_config": copy.deepcopy(model_cfg),
        "seed": settings.seed,
        "config": experiment_config(settings, run_dir),
    }


#: The BenchMARL learners a warm start can start (a PPO loss with a Gaussian actor).
WARM_START_ALGOS = ("mappo", "ippo")


def check(settings: RunSettings) -> None:
    """``ValueError`` for settings a BenchMARL run cannot take (the configs are built, so bad
    names and types fail here, before the run folder is touched)."""
    algo = settings.algo
    if algo not in MARL_ALGOS:
        raise ValueError(f"--algo {algo!r}: not a BenchMARL algorithm ({', '.join(MARL_ALGOS)})")
    if settings.observation not in ("local", "maddpg"):
        raise ValueError(
            f"observation: got {settings.observation!r}; the TorchRL agents observe 'local' "
            "or 'maddpg' (the global state is the critics' separate input)"
        )
    if algo == "maddpg" and settings.action_type != "continuous":
        raise ValueError("--action-type: maddpg needs continuous actions (BenchMARL's MADDPG)")
    if settings.view != "slot" or settings.critic != "local":
        raise ValueError(
            f"--view / --critic are SB3 options; {algo} has its own critic "
            "(centralized for mappo, maddpg, masac; local for ippo)"
        )
    if settings.warm_start is not None and (
        algo not in WARM_START_ALGOS or settings.action_type != "continuous"
    ):
        raise ValueError(
            f"warm_start: {algo} with {settings.action_type} actions cannot take it; allowed: "
            f"{' or '.join(WARM_START_ALGOS)} with continuous actions (or --set warm_start=null)"
        )
    unknown = sorted(set(settings.hyperparams) - set(HYPERPARAM_KEYS))
    if unknown:
        raise ValueError(f"hyperparams: unknown keys {unknown} for {algo}; allowed: "
                         f"{', '.join(HYPERPARAM_KEYS)}")  # fmt: skip
    hp = settings.hyperparams
    _algorithm_config(algo, hp.get("algorithm") or {})
    _model_config(hp.get("model") or {})
    experiment_config(settings, Path("."))
    from relay_gym.training.benchmarl_task import task_game

    task = make_task(settings)
    task_game(task.name, dict(task.config))


# ---------------------------------------------------------------------------- the run
#: Keys of a collected batch that the on-policy updates never read: once GAE has written
#: ``advantage`` and ``value_target`` (BenchMARL's ``process_batch``, before the batch enters the
#: buffer), the PPO losses read only root keys; ``episode`` (the true game's metrics) and
#: ``collector`` (trajectory ids) are for logging.
UNREAD_BY_ON_POLICY_UPDATES = ("next", "episode", "collector")


class RunExperiment(Experiment):
    """A BenchMARL Experiment that lives in a relay-train run folder (no name of its own),
    writes its checkpoints atomically and exports the actor at each.

    Two changes of speed that leave every number of the run as BenchMARL's would be: the
    collector's env gets its specs locked (TorchRL then caches its step bookkeeping instead of
    rebuilding it every step; a ``TransformedEnv`` is created unlocked), and the on-policy
    buffers store only what the updates read (:data:`UNREAD_BY_ON_POLICY_UPDATES` is dropped on
    the way in, so each minibatch gathers fewer tensors).
    """

    def __init__(self, *args: Any, run_dir: Path, on_checkpoint: Any, **kwargs: Any) -> None:
        self._run_dir = Path(run_dir)
        self._on_checkpoint = on_checkpoint
        super().__init__(*args, **kwargs)

    def _setup_algorithm(self) -> None:
        from torchrl.envs import ExcludeTransform

        super()._setup_algorithm()
        if self.on_policy:
            for buffer in self.replay_buffers.values():
                buffer.append_transform(
                    ExcludeTransform(*UNREAD_BY_ON_POLICY_UPDATES, inverse=True)
                )

    def _setup_collector(self) -> None:
        super()._setup_collector()
        if not self.config.collect_with_grad:
            self.collector.env.set_spec_lock_(True)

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
        folder = self.folder_name / "checkpoints"
        folder.mkdir(parents=False, exist_ok=True)
        path = folder / f"checkpoint_{self.total_frames}.pt"
        keep = self.config.keep_checkpoints_num
        if path in self._checkpointed_files:  # saved again at the same count (at the end)
            self._checkpointed_files.remove(path)
        elif keep is not None:
            while len(self._checkpointed_files) >= keep:
                self._checkpointed_files.popleft().unlink(missing_ok=True)
        tmp = folder / f"checkpoint_{self.total_frames}.partial.pt"
        try:
            torch.save(self.state_dict(), tmp)
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
        self._checkpointed_files.append(path)
        self._on_checkpoint(self)


def _group_actor(experiment: Any) -> Any:
    from relay_gym.envs.torchrl_env import GROUP

    return experiment.group_policies[GROUP]


def _load_checkpoint(path: Path) -> int:
    state = torch.load(path, map_location="cpu", weights_only=False)
    return int(state["state"]["total_frames"])


class RelayCallback(Callback):
    """The run's BenchMARL Callback: TensorBoard scalars, training progress for the aids,
    held-out evaluation, progress bar and the stop request; bookkeeping in the monitor."""

    def __init__(self, run: RunFolder, settings: RunSettings, monitor: RunMonitor, heldout: Any,
                 export: Any, stop: GracefulStop, game: Any,
                 entropy: EntropyDecay | None = None) -> None:  # fmt: skip
        super().__init__()
        self.run, self.settings, self.monitor, self.heldout = run, settings, monitor, heldout
        self.export, self.stop, self.game = export, stop, game
        self.entropy = entropy
        self.steps = settings.steps
        self.writer: Any = None
        self.bar: StepBar | None = None
        self._t = time.perf_counter()
        self._frames_at_t = 0
        self.progress = 0.0
        self._collected_at = 0

    # ---------------------------------------------------------- life cycle
    def start(self, experiment: Any, enabled_bar: bool) -> None:
        from torch.utils.tensorboard import SummaryWriter

        frames = int(experiment.total_frames)
        self.writer = SummaryWriter(str(self.run.tb))
        self.bar = StepBar(self.steps, frames, enabled_bar)
        self._frames_at_t = frames
        self._set_progress(experiment, frames)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
        if self.bar is not None:
            self.bar.close()

    def _set_progress(self, experiment: Any, frames: int) -> None:
        self._collected_at = frames
        self.progress = self.monitor.progress(frames)
        for env in experiment.task.envs():
            env.progress = self.progress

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
                w.add_scalar(f"rollout/{label}", metrics[name].float().mean().item(), frames)
            key = ("next", GROUP, "episode_reward")
            if key in batch.keys(True, True):
                done = batch.get(("next", "done")).squeeze(-1)
                w.add_scalar("rollout/ep_rew_mean", batch.get(key)[done].mean().item(), frames)
        # the aids' state while this batch was collected (the progress it was collected at)
        for tag, value in self.monitor.aid_scalars(self._collected_at).items():
            w.add_scalar(tag, value, frames)
        self._set_progress(exp, frames)  # the next batch is collected at the new progress
        if self.entropy is not None:  # the batch's updates ran at the old coefficient
            for value in decay_entropy(exp.losses, self.entropy).values():
                w.add_scalar("train/entropy_coef", value, frames)

    def on_train_end(self, training_td: Any, group: str) -> None:
        exp = self.experiment
        frames = int(exp.total_frames)
        self.monitor.advance(frames)
        w = self.writer
        for key in training_td.keys():
            if key.startswith("loss") or key in ("entropy", "alpha", "grad_norm"):
                w.add_scalar(f"train/{key}", training_td.get(key).float().mean().item(), frames)
        now = time.perf_counter()
        fps = (frames - self._frames_at_t) / max(now - self._t, 1e-9)
        self._t, self._frames_at_t = now, frames
        w.add_scalar("time/fps", fps, frames)
        if self.heldout is not None and (self.monitor.eval_due(frames) or frames >= self.steps):
            self.evaluate(exp, frames)
        self.bar.update_to(frames)
        if self.stop.requested:
            # this iteration has trained in full: checkpoint it as BenchMARL would at its end
            # (its iteration counter is bumped only after this hook)
            exp.n_iters_performed += 1
            exp._save_experiment()
            raise StopRequested

    def evaluate(self, exp: Any, frames: int) -> None:
        from relay_gym.evaluation.torch_models import TorchActorPolicy

        meta = {"n_agents": self.game.n_agents, "scenario": self.game.scenario,
                "observation": self.settings.observation, "view": "agent",
                "action_type": self.settings.action_type}  # fmt: skip
        policy = TorchActorPolicy(_group_actor(exp), meta, self.heldout.config)
        result = self.heldout.evaluate(policy)
        for name, value in result.items():
            self.writer.add_scalar(f"eval/{name}", value, frames)
        for name, value in self.heldout.actor_scalars(policy).items():
            self.writer.add_scalar(f"actor/{name}", value, frames)
        self.writer.flush()
        if self.monitor.record_eval(frames, result["V_mean"]):
            self.export(exp, self.run.model_file("best", ".pt"), eval_V_mean=result["V_mean"],
                        eval_success_rate=result["success_rate"])  # fmt: skip


def train(settings: RunSettings, run: RunFolder, options: Any) -> int:
    """relay-train's trainer for mappo, maddpg, ippo, masac (BenchMARL): train (or resume with
    ``options.resume``) the run of ``settings`` in the locked ``run``; the exit status."""
    from relay_gym.evaluation.torch_models import save_torch_actor
    from relay_gym.training.benchmarl_task import task_game
    from relay_gym.training.heldout import HeldoutEvaluation

    check(settings)
    restore, start = None, 0
    if options.resume:
        candidates = run.checkpoint_files("checkpoint", ".pt")
        for frames, path, _ in iter_loadable(candidates, _load_checkpoint, run):
            restore, start = path, frames
        if restore is None:
            raise ValueError(f"--resume: no BenchMARL checkpoint in {str(run.checkpoints)!r} "
                             f"loads ({len(candidates)} tried)")  # fmt: skip
        print(f"relay-train: resuming {run.path} from {restore.name} ({start} frames)",
              file=sys.stderr)  # fmt: skip
        run.purge_events_after(start)
    monitor = RunMonitor(run, settings, start=start)

    parts = experiment_parts(settings, run.path)
    if restore is not None:
        parts["config"] = dataclasses.replace(parts["config"], restore_file=str(restore))
    task = parts["task"]
    hp = settings.hyperparams_copy()
    game, observation, _ = task_game(task.name, dict(task.config))
    ev = settings.eval
    heldout = HeldoutEvaluation(game, ev.n_states, ev.seed) if ev.n_states > 0 else None

    def export(experiment: Any, path: Path, **extra: Any) -> Path:
        return save_torch_actor(
            _group_actor(experiment), path, config=game, algorithm=settings.algo,
            observation=observation, action_type=settings.action_type,
            extra={"frames": int(experiment.total_frames), "seed": settings.seed,
                   "run": str(run.path), **extra},
        )  # fmt: skip

    def on_checkpoint(experiment: Any) -> None:
        frames = int(experiment.total_frames)
        export(experiment, run.checkpoint_path(frames, ".pt"))
        monitor.checkpoint_done(frames)

    stop = GracefulStop()
    entropy = entropy_schedule(settings.algo, hp.get("algorithm"))
    callback = RelayCallback(run, settings, monitor, heldout, export, stop, game, entropy)
    experiment = RunExperiment(**parts, callbacks=[callback], run_dir=run.path,
                               on_checkpoint=on_checkpoint)  # fmt: skip
    callback.start(experiment, enabled_bar=options.progress_bar)
    monitor.set_running(int(experiment.total_frames))
    interrupted = False
    try:
        with stop, _quiet_benchmarl_bar(), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="SyncDataCollector has been deprecated")
            warnings.filterwarnings("ignore", message="No episode terminated this iteration")
            imitated = restore is None and settings.warm_start is not None
            if imitated:
                warm_start(experiment, settings, game, observation, callback)  # checkpointed
            try:
                if imitated and stop.requested:  # asked during the imitation: stop at its
                    raise StopRequested  # checkpoint, before the first batch
                experiment.run()
            except StopRequested:
                interrupted = True
    finally:
        callback.close()
    frames = int(experiment.total_frames)
    if interrupted:  # the callback (or the warm start) wrote the checkpoint
        return monitor.interrupted(frames)
    final = export(experiment, run.model_file("final", ".pt"))
    if monitor.best_v is None and not run.model_file("best", ".pt").exists():
        export(experiment, run.model_file("best", ".pt"))  # no evaluation: the final actor
    return monitor.finished(frames, f"finished {frames} frames; final actor {final}")


def warm_start(experiment: Any, settings: RunSettings, game: Any, observation: str,
               callback: RelayCallback) -> None:  # fmt: skip
    """Imitate ``settings.warm_start``'s expert (:mod:`relay_gym.training.marl_warm_start`) on
    training states of the run's seed, log the losses, evaluate the imitated actor at frame 0
    and checkpoint it (a resume then starts from it)."""
    from relay_gym.envs.torchrl_env import GROUP
    from relay_gym.training.imitation import WARM_START_SEED_OFFSET
    from relay_gym.training.marl_warm_start import marl_demonstrations, pretrain_benchmarl_ppo

    ws = settings.warm_start
    t0 = time.perf_counter()
    demos = marl_demonstrations(game, observation, ws.n_states,
                                settings.seed + WARM_START_SEED_OFFSET, ws.expert)  # fmt: skip
    history = pretrain_benchmarl_ppo(
        experiment.losses[GROUP], GROUP, demos, epochs=ws.epochs, batch_size=ws.batch_size,
        learning_rate=ws.learning_rate, log_std=ws.log_std, seed=settings.seed,
    )  # fmt: skip
    for epoch, losses in enumerate(history):
        for name, value in losses.items():
            callback.writer.add_scalar(f"warm_start/{name}_loss", value, epoch)
    last = history[-1]
    print(f"relay-train: warm start on {len(demos)} {ws.expert} (game, step) rows in "
          f"{time.perf_counter() - t0:.0f} s; actor loss {last['actor']:.4f}, critic loss "
          f"{last['critic']:.4f}", file=sys.stderr)  # fmt: skip
    if callback.heldout is not None:
        callback.evaluate(experiment, 0)
    experiment._save_experiment()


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
