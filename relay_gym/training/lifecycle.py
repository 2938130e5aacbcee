"""The one run lifecycle of relay-train: what happens around a framework's training.

:func:`run_lifecycle` drives a :class:`TrainerAdapter` (SB3 in :mod:`relay_gym.training.sb3_train`,
BenchMARL in :mod:`relay_gym.training.marl`, the set trainer in :mod:`relay_gym.training.set_train`)
through one run in a locked run folder (:mod:`relay_gym.training.run`):

1. ``--resume``: the newest training-state checkpoint that loads (one that does not is set aside
   as ``.broken`` and named) gives the game steps done; TensorBoard events logged after them are
   purged. A new run starts at 0.
2. The adapter builds its model (or the restored one) and says how many game steps one of its
   iterations is: ``--steps`` is honoured to whole iterations, and the rounding, if any, is
   printed at the start.
3. A new run with ``warm_start`` imitates the expert (:mod:`relay_gym.training.warm_start`), is
   evaluated at game step 0 and checkpointed there; the warm start's record (expert, n_states,
   epochs, the step-0 evaluation) goes into config.yaml, status.json and the metadata of every
   model the run writes (``extra.warm_start``; null when from scratch).
4. The adapter learns; after every iteration it calls :meth:`Lifecycle.after_iteration`, which
   logs the aids' scalars and the speed, evaluates on the held-out states every ``eval.every``
   game steps (the best model by held-out V is exported as ``best_model``), writes a checkpoint
   every ``checkpoint_every`` game steps or when SIGINT / SIGTERM / SIGHUP asked the run to stop,
   and tells the adapter whether to go on. A checkpoint's model keeps the training games'
   episode counts (``extra.aid_episodes``), which a resume gives back before training.
5. At the end: a checkpoint and an evaluation at the last game step, ``final_model``, and
   status ``finished`` (or ``interrupted`` at the stop's checkpoint: exit 130).

TensorBoard: one writer on ``RUN_DIR/tb``, its x-axis game steps (one step of one game, all K
drones) in every framework. ``time/elapsed_s`` (seconds since the run started, the warm start
included; a resumed run adds to its earlier total) is logged first, at every evaluation and at
the end, so wall-clock curves start before the warm start. ``status.json`` keeps it as
``elapsed_s``. A run folder written when SB3 logged drone-slot steps keeps its unit when it
resumes (config.yaml's ``tb_steps_per_game_step``, or for a folder without it the rule of
:func:`relay_gym.models.run_folder.slots_per_game_step`).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, Protocol

from relay_gym.core.config import RelayConfig
from relay_gym.core.policy import BatchPolicy
from relay_gym.models.run_folder import slots_per_game_step
from relay_gym.training.aids import NO_EPISODES, counts_episodes, episodes_extra, read_episodes
from relay_gym.training.heldout import HeldoutEvaluation
from relay_gym.training.monitor import RunMonitor
from relay_gym.training.run import RunFolder
from relay_gym.training.setting_values import resolve_device
from relay_gym.training.settings import RunSettings
from relay_gym.training.signals import GracefulStop, StepBar
from relay_gym.training.warm_start import warm_start_seed

#: Held-out metrics written to TensorBoard (``eval/<name>``) and to the best model's metadata.
EVAL_TAGS = ("success_rate", "V_mean", "V_over_baseline", "T_del_mean", "D_tot_mean")


def run_device(settings: RunSettings) -> str:
    """The torch device a run trains on ("cpu" or "cuda:N"; the settings' ``device``, which
    relay-train has resolved, an ``auto`` resolved now, none: "cpu"): the one place every
    framework reads it."""
    device = str(getattr(settings, "device", None) or "cpu")
    return resolve_device(device) if device == "auto" else device


class TrainerAdapter(Protocol):
    """What a framework gives the lifecycle (module docstring); optionally ``aid_episodes()``
    ({batch: (n,) its games' finished episodes}) and ``resume_aid_episodes(counts)``."""

    #: The suffix of its model files (``.zip``, ``.pt``, ``.set.pt``).
    model_suffix: str

    def state_files(self, run: RunFolder) -> list[tuple[int, Path]]:
        """(game steps, path) of its training-state checkpoints, newest first."""

    def load_state(self, path: Path) -> int:
        """Load a training-state checkpoint (raises if it does not load); its game steps."""

    def build(self, lifecycle: Lifecycle) -> None:
        """Make the model (or finish restoring the loaded one) and its training games."""

    def iteration_steps(self) -> int:
        """Game steps of one training iteration (what ``--steps`` is rounded up to)."""

    def warm_start(self, ws: Any, seed: int) -> tuple[int, list[dict[str, float]]]:
        """Imitate ``ws.expert`` (demonstration states of ``seed``): (rows of demonstrations,
        every epoch's losses)."""

    def learn(self, lifecycle: Lifecycle) -> None:
        """Train to ``settings.steps`` game steps, calling ``after_iteration`` after each
        iteration and stopping when it returns False."""

    def game_steps(self) -> int:
        """Game steps trained so far."""

    def save_state(self, run: RunFolder, game_steps: int, extra: dict[str, Any]) -> None:
        """Write the training-state checkpoint and the model at ``game_steps``
        (``run.checkpoint_path(game_steps, model_suffix)``)."""

    def eval_agents(self) -> tuple[list[int], list[int]]:
        """(trained K, K evaluated besides them) of the held-out evaluations."""

    def policy(self, config: RelayConfig) -> BatchPolicy:
        """The current policy, playing deterministically, for ``config``'s game."""

    def export(self, path: Path, extra: dict[str, Any]) -> Path:
        """Save the current model (device-free) with ``extra`` in its metadata; its path."""

    def status_extra(self) -> dict[str, Any]:
        """Keys of its own for status.json."""


def iter_loadable(
    candidates: list[tuple[int, Path]], load: Any, run: RunFolder
) -> Iterator[tuple[int, Path, Any]]:
    """For resume: (steps, path, loaded) of the newest candidate ``load(path)`` accepts; each
    one that raises is reported on stderr, set aside (``.broken``) and skipped."""
    for steps, path in candidates:
        try:
            loaded = load(path)
        except Exception as exc:  # noqa: BLE001 - any unreadable checkpoint is skipped
            msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            aside = run.set_aside(path)
            print(f"relay-train: skipped checkpoint {path.name} (it does not load: {msg}); "
                  f"set aside as {aside.name}", file=sys.stderr)  # fmt: skip
            continue
        yield steps, path, loaded
        return


class Lifecycle:
    """One run of ``adapter`` in the locked ``run`` (module docstring)."""

    def __init__(self, adapter: TrainerAdapter, settings: RunSettings, run: RunFolder,
                 resume: bool, progress_bar: bool, best_min_success: float | None = None
                 ) -> None:  # fmt: skip
        self.adapter, self.settings, self.run = adapter, settings, run
        self.resume, self.progress_bar = resume, progress_bar
        #: Evaluations where every trained K reaches this success rate beat all others.
        self.best_min_success = best_min_success
        self.stop = GracefulStop()
        self.t0 = time.time()
        self.start = 0
        self.writer: Any = None
        self.bar: StepBar | None = None
        self.monitor = RunMonitor(run, settings, extra_status=self._status_extra)  # execute's
        self.warm_record: dict[str, Any] | None = None
        self._heldout: dict[int, HeldoutEvaluation] = {}
        self._last_eval = -1
        self._last_checkpoint = -1
        self._resumed_episodes: dict[str, Any] | None = None
        self._iteration_start = (0, time.perf_counter())
        config = run.read_config() if run.config_path.exists() else {}
        self._config = config
        self.tb_scale = slots_per_game_step(run.path) if resume else 1  # an old folder's unit
        self._elapsed_before = float(run.status().get("elapsed_s") or 0.0) if resume else 0.0

    # ------------------------------------------------------------------ logging
    def elapsed(self) -> float:
        """Seconds since the run started (warm start included; resumes add up)."""
        return self._elapsed_before + time.time() - self.t0

    def log(self, tag: str, value: float, game_steps: int) -> None:
        """One TensorBoard scalar at ``game_steps``."""
        self.writer.add_scalar(tag, float(value), int(game_steps) * self.tb_scale)

    def progress(self, game_steps: int) -> float:
        """Training progress in [0, 1] (what the aids follow)."""
        return self.monitor.progress(game_steps)

    def tick(self, game_steps: int) -> None:
        """Move the progress bar to ``game_steps``."""
        self.monitor.advance(game_steps)
        if self.bar is not None:
            self.bar.update_to(min(game_steps, self.settings.steps))

    # ------------------------------------------------------------------ the loop
    def after_iteration(self, game_steps: int) -> bool:
        """An iteration ended at ``game_steps``: scalars, then the evaluation and the
        checkpoint when due (the checkpoint also when a stop was asked for); False when the
        adapter is to stop."""
        g = int(game_steps)
        self.tick(g)
        g0, t0 = self._iteration_start
        now = time.perf_counter()
        for tag, value in self.monitor.aid_scalars(g0, self.aid_episodes()).items():
            self.log(tag, value, g)
        self.log("time/fps", (g - g0) / max(now - t0, 1e-9), g)
        self._iteration_start = (g, now)
        if self.monitor.eval_due(g):
            self.evaluate(g)
        if self.monitor.checkpoint_due(g) or self.stop.requested:
            self.checkpoint(g)
        return not self.stop.requested

    def checkpoint(self, game_steps: int) -> None:
        """The adapter's checkpoint at ``game_steps``; status ``running`` there."""
        self.adapter.save_state(self.run, game_steps, self.checkpoint_extra())
        self._last_checkpoint = int(game_steps)
        self.monitor.checkpoint_done(game_steps)

    def extra(self) -> dict[str, Any]:
        """What every model the run saves records in its metadata's ``extra``."""
        return {**self.monitor.extra(), "wall_s": round(self.elapsed(), 1),
                "warm_start": self.warm_record}  # fmt: skip

    def aid_episodes(self) -> dict[str, Any]:
        """The adapter's training games' finished episodes by batch ({} with no aid on)."""
        get = getattr(self.adapter, "aid_episodes", None)
        return {} if get is None or not self.settings.aids.any else dict(get())

    def checkpoint_extra(self) -> dict[str, Any]:
        """:meth:`extra` and, while an aid is on, the games' episode counts (checkpoints)."""
        return {**self.extra(), **(episodes_extra(self.aid_episodes()) if self.settings.aids.any
                                   else {})}  # fmt: skip

    def _resume_episodes(self) -> None:
        """Hand the resumed checkpoint's episode counts to the adapter (module docstring)."""
        resume = getattr(self.adapter, "resume_aid_episodes", None)
        if self._resumed_episodes is not None and resume is not None and self.settings.aids.any:
            resume(self._resumed_episodes)
        elif self.resume and counts_episodes(self.settings.aids):
            print(f"relay-train: warning: {NO_EPISODES.format(steps=self.start)}",
                  file=sys.stderr)  # fmt: skip

    def _status_extra(self) -> dict[str, Any]:
        return {**self.adapter.status_extra(), "elapsed_s": round(self.elapsed(), 1),
                "warm_start": self.warm_record}  # fmt: skip

    # ------------------------------------------------------------------ evaluation
    def evaluate(self, game_steps: int) -> dict[str, float]:
        """Play the policy on the held-out states of every trained K (and the extra K), log
        ``eval/*`` and ``actor/*`` (per K under ``K_<k>/`` when several K are trained or
        evaluated: ``eval/*`` is then the summary over the trained K: the lowest success rate,
        the mean V and the mean V / baseline V), and export ``best_model`` when it is the best
        so far; returns the summary."""
        trained, besides = self.adapter.eval_agents()
        every = sorted(set(trained) | set(besides))
        results = {}
        for K in every:
            ev = self._evaluation(K)
            policy = self.adapter.policy(ev.config)
            res = ev.evaluate(policy)
            results[K] = res
            prefix = "" if len(every) == 1 else f"K_{K}/"
            for name in EVAL_TAGS:
                self.log(f"{prefix}eval/{name}", res[name], game_steps)
            for name, value in ev.actor_scalars(policy).items():
                self.log(f"{prefix}actor/{name}", value, game_steps)
        rows = [results[K] for K in trained]
        summary = {name: sum(r[name] for r in rows) / len(rows) for name in EVAL_TAGS}
        summary["success_rate"] = min(r["success_rate"] for r in rows)
        if len(every) > 1:
            for name in EVAL_TAGS:
                self.log(f"eval/{name}", summary[name], game_steps)
        self.log("time/elapsed_s", self.elapsed(), game_steps)
        self.writer.flush()
        score = summary["V_over_baseline"] if len(trained) > 1 else None
        floor = self.best_min_success
        tier = int(floor is not None and summary["success_rate"] >= floor)
        self._last_eval = int(game_steps)
        if self.monitor.record_eval(game_steps, summary["V_mean"], score=score, tier=tier):
            best = {"V": self.monitor.best_v, "score": self.monitor.best_score, "tier": tier}
            self.adapter.export(self.run.model_file("best", self.adapter.model_suffix),
                                {**self.extra(), "eval": summary, "best": best})  # fmt: skip
        return summary

    def _evaluation(self, K: int) -> HeldoutEvaluation:
        if K not in self._heldout:
            s = self.settings
            cfg = RelayConfig.for_scenario(s.scenario, n_agents=K,
                                           horizon_factor=s.horizon_factor)  # fmt: skip
            self._heldout[K] = HeldoutEvaluation(cfg, s.eval.n_states, s.eval.seed)
        return self._heldout[K]

    def _restore_best(self) -> None:
        """The best evaluation so far: the best model's own record (status.json's for folders
        written before models carried it)."""
        from relay_gym.models.formats import meta_path

        path = meta_path(self.run.model_file("best", self.adapter.model_suffix))
        try:
            best = json.loads(path.read_text())["extra"]["best"]
        except (OSError, ValueError, KeyError, TypeError):
            return
        m = self.monitor
        m.best_v, m.best_score, m.best_tier = best["V"], best["score"], int(best["tier"])

    # ------------------------------------------------------------------ the run
    def _restore(self) -> int:
        candidates = self.adapter.state_files(self.run)
        for steps, path, _ in iter_loadable(candidates, self.adapter.load_state, self.run):
            print(f"relay-train: resuming {self.run.path} from {path.name} ({steps:,} game "
                  "steps)", file=sys.stderr)  # fmt: skip
            self.run.purge_events_after(steps * self.tb_scale)
            model = self.run.checkpoint_path(steps, self.adapter.model_suffix)
            self._resumed_episodes = read_episodes(model)
            return steps
        raise ValueError(f"--resume: no checkpoint in {str(self.run.checkpoints)!r} loads "
                         f"({len(candidates)} tried)")  # fmt: skip

    def _announce_rounding(self) -> None:
        per = max(int(self.adapter.iteration_steps()), 1)
        steps = self.settings.steps
        planned = -(-steps // per) * per
        if planned != steps:
            print(f"relay-train: --steps {steps:,} is trained as {planned:,} game steps (whole "
                  f"iterations of {per:,} game steps)", file=sys.stderr)  # fmt: skip

    def _record_config(self) -> None:
        """config.yaml: the warm start's record, and (a new run) TensorBoard in game steps."""
        doc = dict(self._config)
        if not doc:
            return
        doc["warm_start"] = self.warm_record
        if not self.resume:
            doc["tb_steps_per_game_step"] = 1
        self.run.write_config(doc)

    def _warm_start(self) -> None:
        ws = self.settings.warm_start
        t0 = time.perf_counter()
        rows, history = self.adapter.warm_start(ws, warm_start_seed(self.settings.seed))
        for epoch, losses in enumerate(history):
            for name, value in losses.items():
                self.writer.add_scalar(f"warm_start/{name}_loss", value, epoch)
        last = ", ".join(f"{k} loss {v:.4f}" for k, v in (history[-1] if history else {}).items())
        print(f"relay-train: warm start on {rows:,} {ws.expert} rows ({ws.n_states:,} "
              f"states, {ws.epochs} epochs) in {time.perf_counter() - t0:.0f} s; {last}",
              file=sys.stderr)  # fmt: skip
        self.warm_record = {"expert": ws.expert, "n_states": ws.n_states, "epochs": ws.epochs,
                            "step_0": None}  # fmt: skip
        if self.settings.eval.n_states > 0:
            res = self.evaluate(0)
            kept = ("success_rate", "V_mean", "V_over_baseline")
            self.warm_record["step_0"] = {k: res[k] for k in kept}
        self.checkpoint(0)  # a resume after this starts from the imitated model

    def execute(self) -> int:
        """The run (module docstring); relay-train's exit status."""
        from torch.utils.tensorboard import SummaryWriter

        s = self.settings
        if self.resume:
            self.start = self._restore()
            self.warm_record = self.run.status().get("warm_start", self._config.get("warm_start"))
        self.monitor = RunMonitor(self.run, s, start=self.start, extra_status=self._status_extra)
        if self.resume:
            self._restore_best()
        self.writer = SummaryWriter(str(self.run.tb))
        try:
            with self.stop:
                return self._train()
        finally:
            self.writer.close()
            if self.bar is not None:
                self.bar.close()

    def _train(self) -> int:
        s, start = self.settings, self.start
        self._record_config()  # TensorBoard's unit before the first event
        self.log("time/elapsed_s", self.elapsed(), start)
        self.adapter.build(self)
        self._resume_episodes()
        self._announce_rounding()
        self.monitor.set_running(start)
        imitated = not self.resume and s.warm_start is not None
        if imitated:
            self._warm_start()
            self._record_config()
        if imitated and self.stop.requested:  # asked during the warm start: stop at its
            return self.monitor.interrupted(start)  # checkpoint
        self.bar = StepBar(s.steps, start, self.progress_bar)
        self._iteration_start = (start, time.perf_counter())
        self.adapter.learn(self)
        self.bar.close()
        if self.stop.requested:  # the adapter stopped at its iteration end's checkpoint
            if self._last_checkpoint < 0:
                self.checkpoint(int(self.adapter.game_steps()))
            return self.monitor.interrupted(self._last_checkpoint)
        g = int(self.adapter.game_steps())
        if not self.run.checkpoint_path(g, self.adapter.model_suffix).exists():
            self.checkpoint(g)
        if s.eval.n_states > 0 and self._last_eval != g and (g > start or self._last_eval < 0):
            self.evaluate(g)
        self.log("time/elapsed_s", self.elapsed(), g)
        final = self.adapter.export(self.run.model_file("final", self.adapter.model_suffix),
                                    self.extra())  # fmt: skip
        return self.monitor.finished(g, f"finished {g:,} game steps; final model {final}")


def run_lifecycle(adapter: TrainerAdapter, settings: RunSettings, run: RunFolder, options: Any,
                  best_min_success: float | None = None) -> int:  # fmt: skip
    """relay-train's trainer for any framework: train (or resume, with ``options.resume``) the
    run of ``settings`` in the locked ``run`` through ``adapter``; the exit status."""
    return Lifecycle(adapter, settings, run, bool(options.resume), bool(options.progress_bar),
                     best_min_success).execute()  # fmt: skip
