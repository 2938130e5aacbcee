"""Training with BenchMARL on the native TorchRL env: MAPPO, MADDPG, IPPO and MASAC for
``relay-train`` (needs the ``benchmarl`` extra).

A :class:`BenchMARLAdapter` puts one BenchMARL ``Experiment`` on
:class:`relay_gym.training.benchmarl_task.RelayTask` (the group ``"agents"``: K drones sharing
one actor; MAPPO, MADDPG and MASAC with a centralized critic on the global state, IPPO with a
local one) into the run lifecycle (:mod:`relay_gym.training.lifecycle`: resume, warm start,
held-out evaluation, checkpoints, best and final actor, TensorBoard in game steps). ``--steps``
counts game steps (BenchMARL's frames), trained in whole batches of
``hyperparams.frames_per_batch``; the configs and their checks are
:mod:`relay_gym.training.marl_config`'s. Sampling, training and buffers are on the run's
device; the exported actors are device-free.

Run folder: ``checkpoints/checkpoint_<N>.pt`` BenchMARL's experiment state (losses,
optimizers, collector, counters; the newest two kept, written atomically; off-policy replay
buffers left out, so a resumed MADDPG / MASAC run starts with an empty buffer) beside the actor
``checkpoints/step_<N>.pt``; ``best_model.pt`` and ``final_model.pt`` (relay-eval --policy
RUN_DIR).

TensorBoard, besides the lifecycle's: ``rollout/success_rate``, ``rollout/V_mean``,
``rollout/T_del_mean``, ``rollout/D_tot_mean``, ``rollout/ep_rew_mean`` (the learner's team
return, bonus included) per collected batch, ``train/<loss>`` per update. With
``hyperparams.algorithm`` ``entropy_decay: f`` (and optionally ``entropy_floor``), MAPPO's and
IPPO's entropy coefficient is multiplied by f after every collected batch
(:mod:`relay_gym.training.entropy_schedule`; the paper's 0.2 x 0.995), logged as
``train/entropy_coef``; the checkpoints carry it.

Warm start (MAPPO and IPPO with continuous actions): the actor's deterministic action (the
TanhNormal's) and its scale (towards exp(log_std)) and every drone's value are fitted to the
expert's (game, step) rows in place, so BenchMARL's collector and optimisers see the imitated
weights. BenchMARL's tqdm bar, TorchRL's deprecation warnings and coloured INFO lines are not
shown (:func:`quiet_benchmarl`): relay-train reports the run itself.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import functools
import os
import warnings
from collections import deque
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import torch
from benchmarl.experiment import Experiment
from benchmarl.experiment.callback import Callback

from relay_gym.models.run_folder import checkpoint_name
from relay_gym.training.entropy_schedule import decay_entropy
from relay_gym.training.marl_config import (  # noqa: F401 - check: relay-train's framework check
    check,
    entropy_schedule,
    experiment_parts,
    make_task,
)
from relay_gym.training.run import RunFolder, partial_path
from relay_gym.training.settings import RunSettings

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
        path = folder / f"checkpoint_{int(self.total_frames):012d}.pt"
        keep = self.config.keep_checkpoints_num
        if path in self._checkpointed_files:  # saved again at the same count (at the end)
            self._checkpointed_files.remove(path)
        elif keep is not None:
            while len(self._checkpointed_files) >= keep:
                self._checkpointed_files.popleft().unlink(missing_ok=True)
        tmp = partial_path(path)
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


class StopRequested(KeyboardInterrupt):
    """Raised inside the BenchMARL loop when the lifecycle asks the run to stop (a
    KeyboardInterrupt, so BenchMARL closes as it does on Ctrl-C)."""


class RelayCallback(Callback):
    """The BenchMARL side of the lifecycle: rollout and loss scalars, the aids' progress and
    the entropy schedule after every collected batch, and
    :meth:`relay_gym.training.lifecycle.Lifecycle.after_iteration` after every update."""

    def __init__(self, adapter: BenchMARLAdapter, lifecycle: Any) -> None:
        super().__init__()
        self.a, self.lifecycle = adapter, lifecycle

    def on_batch_collected(self, batch: Any) -> None:
        from relay_gym.envs.torchrl_env import GROUP, episode_metrics_of
        from relay_gym.training.benchmarl_task import LOGGED

        exp, log = self.experiment, self.lifecycle.log
        frames = int(exp.total_frames)
        metrics = episode_metrics_of(batch)
        if metrics["V"].numel():
            for name, label in LOGGED.items():
                log(f"rollout/{label}", metrics[name].float().mean().item(), frames)
            key = ("next", GROUP, "episode_reward")
            if key in batch.keys(True, True):
                done = batch.get(("next", "done")).squeeze(-1)
                log("rollout/ep_rew_mean", batch.get(key)[done].mean().item(), frames)
        self.a.set_progress(self.lifecycle.progress(frames))  # the next batch's progress
        if self.a.entropy is not None:  # the batch's updates ran at the old coefficient
            for value in decay_entropy(exp.losses, self.a.entropy).values():
                log("train/entropy_coef", value, frames)

    def on_train_end(self, training_td: Any, group: str) -> None:
        exp = self.experiment
        frames = int(exp.total_frames)
        for key in training_td.keys():
            if key.startswith("loss") or key in ("entropy", "alpha", "grad_norm"):
                value = training_td.get(key).float().mean().item()
                self.lifecycle.log(f"train/{key}", value, frames)
        self.a.in_iteration = True  # a checkpoint now counts this iteration as done
        try:
            go_on = self.lifecycle.after_iteration(frames)
        finally:
            self.a.in_iteration = False
        if not go_on:
            raise StopRequested


@contextlib.contextmanager
def quiet_benchmarl() -> Iterator[None]:
    """BenchMARL's own tqdm bar (in iterations) off, and neither TorchRL's deprecation
    warnings nor its coloured INFO lines printed: relay-train reports the run itself."""
    import logging

    import benchmarl.experiment.experiment as module

    old, torchrl_logger = module.tqdm, logging.getLogger("torchrl")
    level = torchrl_logger.level
    module.tqdm = functools.partial(old, disable=True)
    torchrl_logger.setLevel(logging.WARNING)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*SyncDataCollector.*deprecated")
            warnings.filterwarnings("ignore", category=DeprecationWarning, module="torchrl")
            warnings.filterwarnings("ignore", message="No episode terminated this iteration")
            # relay-train prints the rounding of --steps itself
            warnings.filterwarnings("ignore", message=r"total_frames .* is not exactly divisible")
            yield
    finally:
        module.tqdm = old
        torchrl_logger.setLevel(level)


def demonstration_inputs(observation: str) -> Any:
    """The warm start's ``record``: every drone's ``observation`` ("local" or "maddpg") and the
    global state (the centralized critic's input) of the active games, by name."""
    from relay_gym.core.observations import agent_observations, global_state

    def record(engine: Any, active: np.ndarray) -> dict[str, np.ndarray]:
        return {"obs": agent_observations(engine, observation)[active],
                "state": global_state(engine)[active]}  # fmt: skip

    return record


def imitation_loss(loss_module: Any, group: str, log_std: float) -> Any:
    """MAPPO's and IPPO's imitation loss on (game, step) rows: the actor's deterministic action
    (the TanhNormal's, what every evaluation plays) by its squared error to the expert's, its
    scale towards exp(log_std) (PPO still explores, near the expert), every drone's value by
    its squared error to the team's return."""
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    actor, critic = loss_module.actor_network, loss_module.critic_network
    target_scale = float(np.exp(log_std))

    def loss(d: Any) -> tuple[Any, dict[str, Any]]:
        obs = d.inputs["obs"]
        agents = TensorDict({"observation": obs}, batch_size=obs.shape[:2])
        td = TensorDict({group: agents, "state": d.inputs["state"]}, batch_size=obs.shape[:1])
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            out = actor(td)
        action = ((out.get((group, "action")) - d.actions) ** 2).mean()
        scale = ((out.get((group, "scale")) - target_scale) ** 2).mean()
        value = critic(td).get((group, "state_value")).squeeze(-1)  # (m, K)
        value_loss = ((value - d.returns[:, None]) ** 2).mean()
        return action + scale + value_loss, {"actor": action, "scale": scale,
                                             "critic": value_loss}  # fmt: skip

    return loss


class BenchMARLAdapter:
    """A BenchMARL ``Experiment`` in the run lifecycle
    (:class:`relay_gym.training.lifecycle.TrainerAdapter`)."""

    model_suffix = ".pt"

    def __init__(self, settings: RunSettings) -> None:
        from relay_gym.training.benchmarl_task import task_game
        from relay_gym.training.lifecycle import run_device

        self.settings = settings
        self.device = run_device(settings)
        task = make_task(settings)
        self.game, self.observation, _ = task_game(task.name, dict(task.config))
        self.entropy = entropy_schedule(settings.algo, settings.hyperparams.get("algorithm"))
        self.restore: Path | None = None
        self.experiment: Any = None
        self.in_iteration = False
        self._extra: Any = None

    def state_files(self, run: RunFolder) -> list[tuple[int, Path]]:
        return run.checkpoint_files("checkpoint", ".pt")

    def load_state(self, path: Path) -> int:
        state = torch.load(path, map_location="cpu", weights_only=False)
        self.restore = path
        return int(state["state"]["total_frames"])

    def build(self, lifecycle: Any) -> None:
        parts = experiment_parts(self.settings, lifecycle.run.path, self.device)
        if self.restore is not None:
            parts["config"] = dataclasses.replace(parts["config"], restore_file=str(self.restore))
        self._extra = lifecycle.checkpoint_extra  # also BenchMARL's own save at the end
        with quiet_benchmarl():
            self.experiment = RunExperiment(**parts, callbacks=[RelayCallback(self, lifecycle)],
                                            run_dir=lifecycle.run.path,
                                            on_checkpoint=self._export_checkpoint)  # fmt: skip
        self.set_progress(lifecycle.progress(self.game_steps()))

    def set_progress(self, progress: float) -> None:
        """The aids' training progress of the collector's games."""
        for env in self.experiment.task.envs():
            env.progress = progress

    def iteration_steps(self) -> int:
        return int(self.experiment.config.collected_frames_per_batch(self.experiment.on_policy))

    def warm_start(self, ws: Any, seed: int) -> tuple[int, list[dict[str, float]]]:
        """MAPPO and IPPO: fit the actor and critic to the expert's (game, step) rows in place,
        so BenchMARL's collector and optimisers see the imitated weights."""
        from relay_gym.envs.torchrl_env import GROUP
        from relay_gym.training.warm_start import demonstrations, fit

        demos = demonstrations(self.game, ws.n_states, seed, ws.expert,
                               demonstration_inputs(self.observation), "continuous")  # fmt: skip
        loss_module = self.experiment.losses[GROUP]
        networks = (loss_module.actor_network, loss_module.critic_network)
        params = [p for net in networks for p in net.parameters() if p.requires_grad]
        loss = imitation_loss(loss_module, GROUP, ws.log_std)
        return len(demos), fit([demos.to(self.device)], loss, params, ws.epochs, ws.batch_size,
                               ws.learning_rate, self.settings.seed)  # fmt: skip

    def learn(self, lifecycle: Any) -> None:
        try:
            with quiet_benchmarl():
                self.experiment.run()
        except StopRequested:
            pass

    def game_steps(self) -> int:
        return int(self.experiment.total_frames)

    def save_state(self, run: RunFolder, game_steps: int, extra: dict[str, Any]) -> None:
        """BenchMARL's experiment state (``checkpoint_<N>.pt``) and the actor (``step_<N>.pt``);
        inside an iteration's hook the iteration counts as done, as BenchMARL's own saves at
        its end would count it."""
        exp = self.experiment
        exp.n_iters_performed += int(self.in_iteration)
        try:
            exp._save_experiment()
        finally:
            exp.n_iters_performed -= int(self.in_iteration)

    def _export_checkpoint(self, experiment: Any) -> None:
        path = experiment.folder_name / "checkpoints"
        self.export(path / checkpoint_name(int(experiment.total_frames), ".pt"), self._extra())

    def eval_agents(self) -> tuple[list[int], list[int]]:
        return [self.game.n_agents], []

    def policy(self, config: Any) -> Any:
        from relay_gym.models.torch_actor import TorchActorPolicy

        meta = {"n_agents": self.game.n_agents, "scenario": self.game.scenario,
                "observation": self.settings.observation, "view": "agent",
                "action_type": self.settings.action_type}  # fmt: skip
        return TorchActorPolicy(self._cpu_actor(), meta, config)

    def _cpu_actor(self) -> Any:
        """The group's actor on the CPU (a copy when it trains elsewhere): what the held-out
        states are played with and what the files hold (device-free)."""
        actor = _group_actor(self.experiment)
        return actor if self.device == "cpu" else copy.deepcopy(actor).to("cpu")

    def export(self, path: Path, extra: dict[str, Any]) -> Path:
        from relay_gym.models.torch_actor import save_torch_actor

        s = self.settings
        return save_torch_actor(self._cpu_actor(), path, config=self.game, algorithm=s.algo,
                                observation=self.observation, action_type=s.action_type,
                                extra=extra)  # fmt: skip

    def status_extra(self) -> dict[str, Any]:
        return {}

    def _engine(self) -> Any:
        """The aided engine of the collector's games (BenchMARL's test env is never played)."""
        from relay_gym.training.benchmarl_task import _base

        return _base(self.experiment.collector.env).engine

    def aid_episodes(self) -> dict[str, Any]:
        """The training games' finished episodes (the aids' episode windows)."""
        engine = self._engine()
        return {"games": engine.episodes_done()} if hasattr(engine, "episodes_done") else {}

    def resume_aid_episodes(self, counts: dict[str, Any]) -> None:
        """Continue them: the collector's games, started when it was made, start again with
        the counts' episode numbers (and the curriculum's band of those)."""
        from relay_gym.training.aids import resume_batch

        resume_batch(self._engine(), counts, "games")
        self.experiment.collector.reset()


def train(settings: RunSettings, run: RunFolder, options: Any) -> int:
    """relay-train's trainer for mappo, maddpg, ippo, masac: the run lifecycle
    (:mod:`relay_gym.training.lifecycle`) over a :class:`BenchMARLAdapter`; the exit status."""
    from relay_gym.training.lifecycle import run_lifecycle

    return run_lifecycle(BenchMARLAdapter(settings), settings, run, options)
