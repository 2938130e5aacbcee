"""Training one team-size-invariant policy across several K: MAPPO-style PPO with the
set actor and the pooled critic of :mod:`relay_gym.evaluation.set_models`, in stages cycling K.

    python -m relay_gym.training.set_train --scenario iso --agents 1 3 5 --steps 3000000 \\
        --stage-steps 100000 --seed 0 --out runs/set_iso [--set key=value ...] [--resume]

Stages: stage s trains at K = ``agents[s % len(agents)]`` for ``stage_steps`` game steps (one
step of one game, all K drones: BenchMARL's frames), until ``--steps`` game steps in all. The
actor, the critic and their Adam state are the same modules in every stage (their weights do not
depend on K), so a stage starts from the previous stage's state dicts; each stage builds its own
batch of ``n_games`` games of its K (:class:`relay_gym.training.aids.AidedEngine`: the training
aids, driven by the overall progress = game steps done / ``--steps``).

The algorithm (one shared actor for all drones, a centralized critic, the team reward): every
iteration plays ``n_steps`` steps of the ``n_games`` games with actions sampled from the actor,
computes GAE(``gae_lambda``) advantages of the team reward (truncation at T_max bootstrapped with
the critic's value of the last state), and runs ``epochs`` passes of ``minibatches`` minibatches
of PPO's clipped objective (each drone's own probability ratio, its game's advantage), a value
loss and an entropy bonus, clipping the gradient norm. Rewards are divided by budget(K + 2; K)
during training only, so that the value targets of different K have similar scales; V and the
episode metrics are always the true game's.

Actions: discrete (the actor's logits over SPEC.md's 9 or 27 actions) or continuous
(``action_type: continuous``: a Gaussian with a learned state-independent standard deviation,
its samples decoded as SPEC.md's continuous actions, which the engine clips).

Warm start (``warm_start``, null by default): before the first stage the actor and the critic
imitate an expert (the baseline or the planner) on its episodes at every stage K
(:mod:`relay_gym.training.set_warm_start`); the imitated actor is evaluated at game step 0, so
that the best model is never worse on the held-out states than imitation alone, and a
checkpoint at game step 0 keeps it for ``--resume``.

Settings (``--set key=value``, YAML values; recorded in ``config.yaml``): the fields of
:class:`SetTrainSettings`.

Run folder (relay-train's layout, :mod:`relay_gym.training.run`; through relay-train the set
trainer's settings are in ``set_config.yaml`` beside relay-train's ``config.yaml``)::

    config.yaml                  settings, command, versions
    status.json                  relay-train's status (relay_gym.training.monitor.RunMonitor):
                                 state (running, interrupted, failed, finished), game_steps,
                                 best_eval_V (the best model's mean held-out V over the trained K),
                                 best_eval_score (its eval/score), stage, frames_per_k
    tb/K_<k>/                    TensorBoard per K: rollout/success_rate, rollout/V_mean,
                                 rollout/T_del_mean, rollout/ep_rew_mean (learner's scaled return),
                                 train/policy_loss, train/value_loss, train/entropy,
                                 train/shaping_on, eval/success_rate, eval/V_mean,
                                 eval/V_over_baseline (held-out states, C_time 1.5)
    tb/all/                      time/fps, train/stage_K, eval/score (mean V / baseline V over the
                                 trained K), eval/V_mean (mean V over the trained K),
                                 eval/min_success_rate (the lowest over the trained K),
                                 warm_start/actor_loss and critic_loss (per imitation epoch)
    checkpoints/checkpoint_<N>.pt  training state at stage ends (and on SIGINT / SIGTERM):
                                 actor, critic and optimizer state dicts, counters, generators
    checkpoints/step_<N>.set.pt  the actor then (+ .set.meta.json): what relay-eval plays in a
                                 run folder without a best or final model
    best_model.set.pt            the best actor by eval/score among the evaluations at which
                                 every trained K reached best_min_success (while none has:
                                 among all); final_model.set.pt the last

``--resume`` takes the saved settings (only a longer ``--steps`` is read from the command line)
and continues from the newest ``checkpoint_<N>.pt`` (the stage and its remaining steps, the step
counter, the aids' schedules, the TensorBoard runs); the games of the interrupted stage start
from new states.

Evaluations and checkpoints follow relay-train's cadences (:class:`RunMonitor`'s
``eval_due`` / ``checkpoint_due``, checked after every iteration) and the last game step: an
evaluation when the game steps reach the next multiple of ``eval.every`` after the last one, a
checkpoint likewise with ``checkpoint_every``, and both at the end of the run. An evaluation
plays the actor deterministically on ``eval.n_states`` held-out states per K (seed
``eval.seed``, not the evaluation sets' seed; none when ``eval.n_states`` is 0) with the
harness's rollout (:class:`relay_gym.training.heldout.HeldoutEvaluation`), at the trained K and at
``eval_agents`` (K never trained on, to watch zero-shot play). The stages need no evaluation of
their own: a stage ends by its game-step count alone, and a checkpoint records the stage and
the steps done in it, so one written in the middle of a stage resumes it exactly. Through
relay-train those are relay-train's settings (:func:`settings_from_run`); run as
``python -m relay_gym.training.set_train`` they are ``eval_states`` and ``heldout_seed``, with
both cadences one stage (``stage_steps`` rounded up to whole iterations), so that its
evaluations and checkpoints fall at the stage ends (:func:`standalone_run_settings`).

Stopping: the first SIGINT / SIGTERM ends the current iteration, writes a checkpoint and status
``interrupted`` (exit status 130); a second one stops at once (status ``interrupted`` at the
newest checkpoint), as every relay-train trainer does
(:class:`relay_gym.training.run.GracefulStop`).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from relay_gym.core.actions import ActionDecoder, check_action_type
from relay_gym.core.budget import budget_values
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.evaluation.set_models import (
    SetActor,
    SetArch,
    SetCritic,
    SetModelPolicy,
    observe,
    save_set_model,
)
from relay_gym.training.aids import AidedEngine, TrainingAids
from relay_gym.training.heldout import HeldoutEvaluation
from relay_gym.training.monitor import EXIT_INTERRUPTED, RunMonitor
from relay_gym.training.run import GracefulStop, RunFolder, StopNow, iter_loadable, partial_path
from relay_gym.training.set_warm_start import pretrain_set_actor_critic, set_demonstrations
from relay_gym.training.settings import RunSettings, WarmStartSettings

#: Held-out seed of the stage evaluations (the value relay-train uses; not EVAL_BASE_SEED).
HELDOUT_SEED = 31_415
#: Exit status of an interrupted run (relay-train's).
INTERRUPTED = EXIT_INTERRUPTED
#: The training state's checkpoint name (the actor's is relay-train's step_<N>.set.pt).


@dataclasses.dataclass
class SetTrainSettings:
    """Everything a set-training run depends on (``config.yaml``)."""

    scenario: str = "iso"
    agents: list[int] = dataclasses.field(default_factory=lambda: [1, 3, 5])
    """K of the stages, cycled in this order."""
    steps: int = 1_000_000
    """Game steps in all."""
    stage_steps: int = 50_000
    """Game steps per stage (rounded up to whole iterations)."""
    seed: int = 0
    n_games: int = 64
    n_steps: int = 32
    """Steps per game and iteration (an iteration is n_games * n_steps game steps)."""
    epochs: int = 4
    minibatches: int = 4
    lr: float = 3e-4
    gae_lambda: float = 0.95
    clip: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    hidden: int = 64
    embed: int = 64
    horizon_factor: float = 1.0
    """C_time of the training games (SPEC.md: 1.0)."""
    aids: dict[str, Any] = dataclasses.field(
        default_factory=lambda: {"bonus": True, "curriculum": True}
    )
    """The training aids (relay_gym.training.aids.TrainingAids.from_dict)."""
    eval_states: int = 200
    """Held-out states per K of an evaluation (0: none); relay-train's ``eval.n_states``."""
    heldout_seed: int = HELDOUT_SEED
    """Seed of the held-out states; relay-train's ``eval.seed``."""
    eval_agents: list[int] = dataclasses.field(default_factory=list)
    """K evaluated at every stage end besides the trained ones (zero-shot)."""
    best_min_success: float = 0.98
    """The best model is the best ``eval/score`` among the evaluations at which every trained K
    reached this success rate; while none has, the best score of all."""
    action_type: str = "discrete"
    """The actor's actions: ``discrete`` (SPEC.md's 9 or 27) or ``continuous`` (a Gaussian)."""
    warm_start: dict[str, Any] | None = None
    """Imitation of an expert before the first stage (null: none), the fields of
    :class:`relay_gym.training.settings.WarmStartSettings` (expert, n_states per K, epochs,
    batch_size, learning_rate, log_std): :mod:`relay_gym.training.set_warm_start`."""

    def training_config(self, K: int) -> RelayConfig:
        """The training game at K drones (this run's scenario and C_time)."""
        return RelayConfig.for_scenario(self.scenario, n_agents=K,
                                        horizon_factor=self.horizon_factor)  # fmt: skip

    def check(self) -> None:
        """``ValueError`` naming the first bad field."""
        if self.scenario not in SCENARIOS:
            raise ValueError(f"scenario: got {self.scenario!r}; allowed: {', '.join(SCENARIOS)}")
        if not self.agents or any(int(k) < 1 for k in self.agents):
            raise ValueError(f"agents: got {self.agents!r}; allowed: a list of integers >= 1")
        for name in ("steps", "stage_steps", "n_games", "n_steps", "epochs", "minibatches",
                     "hidden", "embed", "eval_states"):  # fmt: skip
            value, low = getattr(self, name), 0 if name == "eval_states" else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{name}: got {value!r}; allowed: an integer >= {low}")
        if self.n_games * self.n_steps < self.minibatches:
            raise ValueError("minibatches: more minibatches than game steps per iteration")
        TrainingAids.from_dict(self.aids)
        check_action_type(self.action_type)
        if (
            isinstance(self.best_min_success, bool)
            or not isinstance(self.best_min_success, (int, float))
            or not 0.0 <= self.best_min_success <= 1.0
        ):
            raise ValueError(
                f"best_min_success: got {self.best_min_success!r}; allowed: a number in [0, 1]"
            )
        WarmStartSettings.from_dict(self.warm_start)


def _parse_set(items: Sequence[str], settings: SetTrainSettings) -> None:
    names = {f.name for f in dataclasses.fields(settings)}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or key not in names:
            raise ValueError(f"--set {item!r}: expected key=value, key one of {sorted(names)}")
        setattr(settings, key, yaml.safe_load(text))


# ------------------------------------------------------------------------------ one K's games
class _Stage:
    """The training games of one K: an aided engine, its state generator and decoder."""

    def __init__(self, s: SetTrainSettings, K: int, seed: int, aids: TrainingAids) -> None:
        self.K = K
        self.config = s.training_config(K)
        self.engine = AidedEngine(self.config, s.n_games, aids, seed=seed)
        self.rng = np.random.default_rng([seed, K])
        self.decoder = ActionDecoder(self.config, s.action_type, name="set actor")
        self.scale = reward_scale(self.config)
        self.engine.reset(sample_initial_states(self.config, s.n_games, self.rng))
        self.episode_return = np.zeros(s.n_games)


def reward_scale(config: RelayConfig) -> float:
    """What the training rewards of ``config``'s game are divided by: budget(K + 2; K)."""
    return float(budget_values(config, config.n_agents + 2.0))


class _Logger:
    """TensorBoard writers: one per K (``tb/K_<k>``) and ``tb/all``."""

    def __init__(self, folder: Path) -> None:
        from torch.utils.tensorboard import SummaryWriter

        self._folder = folder
        self._writers: dict[str, Any] = {}
        self._cls = SummaryWriter

    def scalar(self, run: str, tag: str, value: float, step: int) -> None:
        if run not in self._writers:
            self._writers[run] = self._cls(str(self._folder / run))
        self._writers[run].add_scalar(tag, float(value), int(step))

    def close(self) -> None:
        for w in self._writers.values():
            w.close()


# ------------------------------------------------------------------------------ the status
class SetRunMonitor(RunMonitor):
    """relay-train's :class:`RunMonitor` with the set trainer's status keys: ``stage`` (stages
    done) and ``frames_per_k`` (game steps trained per K)."""

    def __init__(self, run: RunFolder, settings: RunSettings, trainer: SetTrainer) -> None:
        super().__init__(run, settings, start=trainer.game_steps)
        self._trainer = trainer

    def status_extra(self) -> dict[str, Any]:
        t = self._trainer
        frames = {str(k): int(v) for k, v in sorted(t.frames_per_k.items())}
        return {"stage": int(t.stage), "frames_per_k": frames}


def stage_length(s: SetTrainSettings) -> int:
    """Game steps of a whole stage: ``stage_steps`` rounded up to whole iterations."""
    per_iter = s.n_games * s.n_steps
    return -(-s.stage_steps // per_iter) * per_iter


def standalone_run_settings(s: SetTrainSettings) -> RunSettings:
    """The relay-train settings that stand for a run of ``python -m ...set_train`` (what its
    :class:`SetRunMonitor` reads: the length, seed, algorithm name, aids and cadences): an
    evaluation and a checkpoint every :func:`stage_length` game steps, i.e. at the stage ends."""
    every = stage_length(s)
    return RunSettings.from_dict({
        "algo": "set-mappo", "scenario": s.scenario, "agents": int(s.agents[0]),
        "steps": s.steps, "seed": s.seed, "n_games": s.n_games,
        "horizon_factor": s.horizon_factor, "aids": s.aids, "checkpoint_every": every,
        "eval": {"every": every, "n_states": s.eval_states, "seed": s.heldout_seed},
    })  # fmt: skip


# ------------------------------------------------------------------------------ the trainer
class SetTrainer:
    """A set-training run in ``out`` (module docstring). ``run_settings``: the relay-train
    settings of the run (status and model metadata); default :func:`standalone_run_settings`."""

    def __init__(
        self,
        settings: SetTrainSettings,
        out: str | os.PathLike,
        run_settings: RunSettings | None = None,
    ) -> None:
        settings.check()
        self.s = settings
        self.out = Path(out)
        self.folder = RunFolder(self.out)
        self.run_settings = run_settings or standalone_run_settings(settings)
        self.monitor: SetRunMonitor | None = None
        cfg1 = RelayConfig.for_scenario(settings.scenario, n_agents=1)
        self.arch = SetArch(cfg1.jammer, cfg1.directional, settings.hidden, settings.embed,
                            settings.action_type)  # fmt: skip
        torch.manual_seed(settings.seed)
        self.actor = SetActor(self.arch)
        self.critic = SetCritic(self.arch)
        params = list(self.actor.parameters()) + list(self.critic.parameters())
        self.optim = torch.optim.Adam(params, lr=settings.lr, eps=1e-5)
        self.aids = TrainingAids.from_dict(settings.aids)
        self.game_steps = 0
        self.stage = 0
        self.stage_done = 0
        self.frames_per_k: dict[int, int] = {}
        self._restored_best: tuple[float | None, float | None, int] | None = None
        self._heldout: dict[int, HeldoutEvaluation] = {}
        self._recent: dict[int, deque] = {}
        self._warm_history: list[dict[str, float]] = []

    # -------------------------------------------------------------- folder
    def prepare(
        self,
        resume: bool,
        command: str,
        config_name: str = "config.yaml",
        replace: bool = False,
    ) -> None:
        """Create the run folder (refusing a used one without ``resume``, unless ``replace``:
        relay-train has decided that itself), or reload the newest checkpoint with ``resume``;
        then the run's monitor. The settings go to ``config_name`` (relay-train writes its own
        ``config.yaml``, so its adapter :func:`train` names another file)."""
        ckpts = self._checkpoints()
        if resume:
            if not ckpts:
                raise ValueError(f"--resume: no checkpoint in {str(self.out / 'checkpoints')!r}")
            self._resume(ckpts)
        else:
            if not replace and ((self.out / config_name).exists() or ckpts):
                raise ValueError(
                    f"--out: {str(self.out)!r} holds a run; use --resume or a new folder"
                )
            (self.out / "checkpoints").mkdir(parents=True, exist_ok=True)
            config = {"settings": dataclasses.asdict(self.s), "command": command,
                      "versions": {"torch": str(torch.__version__),
                                   "numpy": str(np.__version__)}}  # fmt: skip
            (self.out / config_name).write_text(yaml.safe_dump(config, sort_keys=False))
        self.monitor = SetRunMonitor(self.folder, self.run_settings, self)
        if not resume and self.s.warm_start is not None:
            self._warm_start()
            self._save_checkpoint()  # a resume after this starts from the warm-started state
        if self._restored_best is not None:
            # the checkpoint's own record (a failed run's status.json lacks best_eval_score)
            self.monitor.best_v, self.monitor.best_score, self.monitor.best_tier = (
                self._restored_best
            )

    def _warm_start(self) -> None:
        """Imitate the expert at every stage K (:mod:`relay_gym.training.set_warm_start`)."""
        ws = WarmStartSettings.from_dict(self.s.warm_start)
        assert ws is not None
        t0 = time.time()
        demos = {}
        for K in sorted(set(self.s.agents)):
            cfg = self.s.training_config(K)
            demos[K] = set_demonstrations(cfg, ws.n_states, [self.s.seed, K, 2], ws.expert,
                                          self.s.action_type, reward_scale(cfg))  # fmt: skip
        rows = sum(len(d) for d in demos.values())
        print(f"warm start: {ws.expert} on {ws.n_states} states per K, {rows} game steps "
              f"({time.time() - t0:.0f} s)", flush=True)  # fmt: skip
        self._warm_history = pretrain_set_actor_critic(
            self.actor, self.critic, demos, ws.epochs, ws.batch_size, ws.learning_rate,
            ws.log_std, self.s.seed,
        )  # fmt: skip
        last = self._warm_history[-1]
        print(f"warm start: {ws.epochs} epochs, actor loss {last['actor']:.4f}, critic loss "
              f"{last['critic']:.4f} ({time.time() - t0:.0f} s)", flush=True)  # fmt: skip

    def _checkpoints(self) -> list[tuple[int, Path]]:
        """(game steps, path) of the training-state checkpoints, oldest first."""
        return sorted(self.folder.checkpoint_files("checkpoint", ".pt"))

    def _save_checkpoint(self) -> Path:
        """The training state as ``checkpoint_<N>.pt`` and the actor as ``step_<N>.set.pt``."""
        assert self.monitor is not None
        path = self.out / "checkpoints" / f"checkpoint_{self.game_steps:012d}.pt"
        data = {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "optim": self.optim.state_dict(),
            "game_steps": self.game_steps,
            "stage": self.stage,
            "stage_done": self.stage_done,
            "frames_per_k": self.frames_per_k,
            "best_score": self.monitor.best_score,
            "best_v": self.monitor.best_v,
            "best_tier": self.monitor.best_tier,
            "torch_rng": torch.get_rng_state(),
        }
        tmp = partial_path(path)
        torch.save(data, tmp)
        os.replace(tmp, path)
        self._save_model(self.folder.checkpoint_path(self.game_steps, ".set.pt"))
        return path

    def _resume(self, ckpts: list[tuple[int, Path]]) -> None:
        """Load the newest checkpoint that loads (one that does not is set aside as
        ``.broken``, as relay-train does) and drop the TensorBoard events logged after it."""
        read = lambda path: torch.load(path, map_location="cpu", weights_only=True)  # noqa: E731
        for _, _, data in iter_loadable(ckpts[::-1], read, self.folder):
            self._load(data)
            self.folder.purge_events_after(self.game_steps)
            return
        raise ValueError(f"--resume: no checkpoint in {str(self.out / 'checkpoints')!r} loads")

    def _load(self, data: dict[str, Any]) -> None:
        self.actor.load_state_dict(data["actor"])
        self.critic.load_state_dict(data["critic"])
        self.optim.load_state_dict(data["optim"])
        self.game_steps = int(data["game_steps"])
        self.stage = int(data["stage"])
        self.stage_done = int(data["stage_done"])
        self.frames_per_k = {int(k): int(v) for k, v in data["frames_per_k"].items()}
        best_v, best_score = data.get("best_v"), data.get("best_score")
        self._restored_best = (
            None if best_v is None else float(best_v),
            None if best_score is None else float(best_score),
            int(data.get("best_tier", 0)),
        )
        torch.set_rng_state(data["torch_rng"])

    def _save_model(self, stem: Path) -> Path:
        assert self.monitor is not None
        self.monitor.advance(self.game_steps)
        K = self.s.agents[0]
        config = self.s.training_config(K)
        return save_set_model(
            self.actor, stem, config=config, n_agents_seen=sorted(self.frames_per_k) or [K],
            frames_per_k=self.frames_per_k,
            extra={**self.monitor.extra(), "settings": dataclasses.asdict(self.s)},
        )  # fmt: skip

    # -------------------------------------------------------------- evaluation
    def evaluate(self, log: _Logger) -> tuple[float, float, float]:
        """Held-out evaluation at every trained K and ``eval_agents``; returns (score, V,
        success): the means over the trained K of V / baseline V and of V (best_eval_V's unit),
        and the lowest success rate over the trained K."""
        scores, values, successes = [], [], []
        for K in sorted(set(self.s.agents) | set(self.s.eval_agents)):
            if K not in self._heldout:
                cfg = RelayConfig.for_scenario(self.s.scenario, n_agents=K)
                self._heldout[K] = HeldoutEvaluation(cfg, self.s.eval_states, self.s.heldout_seed)
            ev = self._heldout[K]
            self.actor.eval()
            m = ev.evaluate(SetModelPolicy(self.actor, ev.config))
            self.actor.train()
            for name in ("success_rate", "V_mean", "V_over_baseline", "T_del_mean"):
                log.scalar(f"K_{K}", f"eval/{name}", m[name], self.game_steps)
            print(f"  eval K={K}: success {m['success_rate']:.3f}  V {m['V_mean']:.3f}  "
                  f"V/baseline {m['V_over_baseline']:.3f}", flush=True)  # fmt: skip
            if K in self.s.agents:
                scores.append(m["V_over_baseline"])
                values.append(m["V_mean"])
                successes.append(m["success_rate"])
        score, value = float(np.mean(scores)), float(np.mean(values))
        log.scalar("all", "eval/score", score, self.game_steps)
        log.scalar("all", "eval/V_mean", value, self.game_steps)
        log.scalar("all", "eval/min_success_rate", min(successes), self.game_steps)
        return score, value, float(min(successes))

    def _record(self, monitor: SetRunMonitor, score: float, value: float, success: float) -> None:
        """Keep the best model (``best_min_success``'s rule): an evaluation that reaches the
        floor at every trained K is of a higher tier than every one that does not."""
        tier = int(success >= self.s.best_min_success)
        if monitor.record_eval(self.game_steps, value, score=score, tier=tier):
            self._save_model(self.out / "best_model")

    # -------------------------------------------------------------- PPO
    def _iteration(self, st: _Stage, log: _Logger) -> dict[str, float]:
        s, eng = self.s, st.engine
        gamma = st.config.gamma
        T, G, K = s.n_steps, s.n_games, st.K
        own_buf, ent_buf, act_buf, logp_buf, val_buf = [], [], [], [], []
        rew = np.zeros((T, G))
        done = np.zeros((T, G), dtype=bool)
        recent = self._recent.setdefault(K, deque(maxlen=100))
        for t in range(T):
            own, ents = observe(eng)
            with torch.no_grad():
                dist = self.actor.distribution(own, ents)
                action = dist.sample()
                value = self.critic(own, ents)
            own_buf.append(own)
            ent_buf.append(ents)
            act_buf.append(action)
            logp_buf.append(dist.log_prob(action))
            val_buf.append(value)
            eng.progress = min(self.game_steps / s.steps, 1.0)
            dp, dphi = st.decoder.decode(action.numpy(), G)
            result = eng.step(dp, dphi)
            r = result.reward / st.scale
            st.episode_return += r
            ended = result.terminated | result.truncated
            if result.truncated.any():
                with torch.no_grad():
                    v_last = self.critic(*observe(eng)).numpy()
                r = r + gamma * v_last * result.truncated
            rew[t] = r
            done[t] = ended
            if ended.any():
                idx = np.flatnonzero(ended)
                metrics = eng.episode_metrics(idx)
                for j, g in enumerate(idx):
                    recent.append((float(metrics["success"][j]), float(metrics["V"][j]),
                                   float(metrics["T_del"][j]), st.episode_return[g]))  # fmt: skip
                st.episode_return[idx] = 0.0
                eng.reset(sample_initial_states(st.config, idx.size, st.rng), idx)
            self.game_steps += G
        with torch.no_grad():
            next_value = self.critic(*observe(eng)).numpy()
        values = torch.stack(val_buf).numpy()  # (T, G)
        adv = np.zeros((T, G))
        last = np.zeros(G)
        for t in reversed(range(T)):
            nv = next_value if t == T - 1 else values[t + 1]
            nonterminal = 1.0 - done[t]
            delta = rew[t] + gamma * nv * nonterminal - values[t]
            last = delta + gamma * s.gae_lambda * nonterminal * last
            adv[t] = last
        returns = adv + values
        flat_adv = torch.from_numpy(adv.reshape(-1)).float()
        flat_ret = torch.from_numpy(returns.reshape(-1)).float()
        stats = self._update(
            torch.cat(own_buf), torch.cat(ent_buf), torch.cat(act_buf), torch.cat(logp_buf),
            flat_adv, flat_ret,
        )  # fmt: skip
        if recent:
            arr = np.array(recent)
            stats.update(success_rate=arr[:, 0].mean(), V_mean=arr[:, 1].mean(),
                         T_del_mean=arr[:, 2].mean(), ep_rew_mean=arr[:, 3].mean())  # fmt: skip
        return stats

    def _update(self, own, ents, actions, logp_old, adv, returns) -> dict[str, float]:
        s = self.s
        n = own.shape[0]
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        params = list(self.actor.parameters()) + list(self.critic.parameters())
        sums = {"policy_loss": 0.0, "value_loss": 0.0, "entropy": 0.0}
        count = 0
        for _ in range(s.epochs):
            perm = torch.randperm(n)
            for mb in perm.chunk(s.minibatches):
                dist = self.actor.distribution(own[mb], ents[mb])
                logp = dist.log_prob(actions[mb])  # (b, K)
                ratio = torch.exp(logp - logp_old[mb])
                a = adv[mb][:, None]
                pg = -torch.min(ratio * a, ratio.clamp(1 - s.clip, 1 + s.clip) * a).mean()
                v = self.critic(own[mb], ents[mb])
                vl = 0.5 * ((v - returns[mb]) ** 2).mean()
                ent = dist.entropy().mean()
                loss = pg + s.vf_coef * vl - s.ent_coef * ent
                self.optim.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(params, s.max_grad_norm)
                self.optim.step()
                sums["policy_loss"] += pg.item()
                sums["value_loss"] += vl.item()
                sums["entropy"] += ent.item()
                count += 1
        return {k: v / count for k, v in sums.items()}

    # -------------------------------------------------------------- the run
    def run(self) -> int:
        """Train to ``steps`` game steps (after :meth:`prepare`); returns relay-train's exit
        status: 0 finished, 130 stopped by SIGINT / SIGTERM (module docstring)."""
        monitor = self.monitor
        if monitor is None:
            raise RuntimeError("SetTrainer.run: call prepare() first")
        log = _Logger(self.out / "tb")
        try:
            with GracefulStop() as stop:
                return self._train(monitor, log, stop)
        except StopNow:
            steps = max((n for n, _ in self._checkpoints()), default=0)
            return monitor.interrupted(steps)
        finally:
            log.close()

    def _train(self, monitor: SetRunMonitor, log: _Logger, stop: GracefulStop) -> int:
        s = self.s
        per_iter = s.n_games * s.n_steps
        monitor.set_running(self.game_steps)
        for epoch, losses in enumerate(self._warm_history):
            for name, value in losses.items():
                log.scalar("all", f"warm_start/{name}_loss", value, epoch)
        if self.game_steps == 0 and s.warm_start is not None and s.eval_states > 0:
            self._record(monitor, *self.evaluate(log))  # what imitation alone gives
        while self.game_steps < s.steps:
            K = s.agents[self.stage % len(s.agents)]
            st = _Stage(s, K, s.seed * 1000 + self.stage, self.aids)
            print(f"stage {self.stage}: K={K} from {self.game_steps} game steps", flush=True)
            t0, s0 = time.time(), self.game_steps
            stage_over = False
            while not stage_over and self.game_steps < s.steps:
                stats = self._iteration(st, log)
                self.stage_done += per_iter
                self.frames_per_k[K] = self.frames_per_k.get(K, 0) + per_iter
                for name, value in stats.items():
                    group = "train" if name in ("policy_loss", "value_loss", "entropy") else (
                        "rollout")  # fmt: skip
                    log.scalar(f"K_{K}", f"{group}/{name}", value, self.game_steps)
                bonus = self.aids.bonus
                on = bonus is not None and bonus.active(st.engine.progress)
                log.scalar(f"K_{K}", "train/shaping_on", float(on), self.game_steps)
                stage_over = self.stage_done >= s.stage_steps
                if stage_over:  # counted before any checkpoint of this step: it resumes after
                    self._end_stage(K, log, (self.game_steps - s0) / max(time.time() - t0, 1e-9))
                if stop.requested:
                    self._save_checkpoint()
                    return monitor.interrupted(self.game_steps)
                self._on_schedule(monitor, log)
        final = self._save_model(self.out / "final_model")
        return monitor.finished(self.game_steps, f"finished {self.game_steps} game steps; "
                                f"final model {final}")  # fmt: skip

    def _end_stage(self, K: int, log: _Logger, fps: float) -> None:
        log.scalar("all", "time/fps", fps, self.game_steps)
        log.scalar("all", "train/stage_K", K, self.game_steps)
        print(f"stage {self.stage} done: {fps:.0f} game steps/s", flush=True)
        self.stage += 1
        self.stage_done = 0

    def _on_schedule(self, monitor: SetRunMonitor, log: _Logger) -> None:
        """The evaluation, then the checkpoint, when relay-train's cadences say so, and both
        after the last game step (module docstring)."""
        g, last = self.game_steps, self.game_steps >= self.s.steps
        if self.s.eval_states > 0 and (monitor.eval_due(g) or last):
            self._record(monitor, *self.evaluate(log))
        if monitor.checkpoint_due(g) or last:
            self._save_checkpoint()
            monitor.checkpoint_done(g)


# ------------------------------------------------------------------------------ relay-train
#: ``hyperparams`` keys of a relay-train run that the adapter passes to SetTrainSettings.
ADAPTER_KEYS = ("stage_agents", "stage_steps", "n_steps", "epochs", "minibatches", "lr",
                "gae_lambda", "clip", "ent_coef", "vf_coef", "max_grad_norm", "hidden", "embed",
                "eval_agents", "best_min_success")  # fmt: skip
#: SetTrainSettings fields that relay-train sets itself: ``hyperparams`` key -> relay-train's.
RELAY_TRAIN_KEYS = {"eval_states": "eval.n_states", "heldout_seed": "eval.seed"}


def settings_from_run(settings: Any) -> SetTrainSettings:
    """SetTrainSettings of a relay-train ``RunSettings`` (relay_gym.training.settings): its
    scenario, steps, seed, n_games, horizon_factor and aids; the held-out states from
    ``eval.n_states`` and ``eval.seed`` (the cadences ``eval.every`` and ``checkpoint_every``
    are read by the run's :class:`SetRunMonitor`); the stage K from ``hyperparams.stage_agents``
    (default: ``[agents]``) and the PPO settings from the other :data:`ADAPTER_KEYS` of
    ``hyperparams``; the action type and the warm start from relay-train's ``action_type``
    and ``warm_start``. ``ValueError`` for an unknown key or a bad value.

    ``hyperparams.eval_states`` and ``hyperparams.heldout_seed`` (:data:`RELAY_TRAIN_KEYS`) are
    refused with the name of relay-train's setting, not mapped onto it: a mapped alias would be a
    second key for one number, with a rule for which of the two wins when both are given
    (``eval.n_states`` always has a value, its default 200, so "given" could not even be told
    from the settings), and ``config.yaml`` would record a value that the run did not use.
    A refusal costs one edit of a command line. It comes from relay-train's framework check,
    before the run folder is touched; a run folder whose saved settings hold such a key is
    refused by ``--resume`` too (train it in a new folder)."""
    hp = dict(settings.hyperparams)
    for key, instead in RELAY_TRAIN_KEYS.items():
        if key in hp:
            raise ValueError(
                f"hyperparams.{key}: set by relay-train's {instead} for --algo set-mappo "
                f"(e.g. --set {instead}={hp[key]!r}); remove hyperparams.{key}"
            )
    unknown = sorted(set(hp) - set(ADAPTER_KEYS))
    if unknown:
        raise ValueError(f"hyperparams: unknown keys {unknown}; allowed: {', '.join(ADAPTER_KEYS)}")
    stage_agents = hp.pop("stage_agents", None)
    s = SetTrainSettings(
        scenario=settings.scenario,
        agents=[int(k) for k in stage_agents] if stage_agents else [int(settings.agents)],
        steps=int(settings.steps),
        seed=int(settings.seed),
        n_games=int(settings.n_games),
        horizon_factor=float(settings.horizon_factor),
        aids=settings.aids.as_dict(),
        eval_states=int(settings.eval.n_states),
        heldout_seed=int(settings.eval.seed),
        action_type=str(settings.action_type),
        warm_start=None if settings.warm_start is None else dataclasses.asdict(settings.warm_start),
    )
    for key, value in hp.items():
        setattr(s, key, value)
    s.check()
    return s


def check(settings: Any) -> None:
    """relay-train's framework check (``ValueError`` before the run folder is touched)."""
    settings_from_run(settings)


def train(settings: Any, run: Any, options: Any) -> int:
    """relay-train's trainer: the set run of ``settings`` in ``run`` (a RunFolder: its
    ``path``), resuming with ``options.resume``; the settings of the set trainer go to
    ``set_config.yaml`` beside relay-train's ``config.yaml``. Returns the exit status."""
    trainer = SetTrainer(settings_from_run(settings), run.path, run_settings=settings)
    trainer.prepare(bool(options.resume), "relay-train", config_name="set_config.yaml",
                    replace=True)  # fmt: skip
    return trainer.run()


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m relay_gym.training.set_train``."""
    p = argparse.ArgumentParser(
        prog="python -m relay_gym.training.set_train",
        description="Train one team-size-invariant set policy across several K (stages).",
    )
    p.add_argument("--scenario", default="iso", choices=list(SCENARIOS))
    p.add_argument("--agents", nargs="+", type=int, required=True, metavar="K",
                   help="K of the stages, cycled in this order (e.g. 1 3 5)")  # fmt: skip
    p.add_argument("--steps", type=int, required=True, help="game steps in all")
    p.add_argument("--stage-steps", type=int, default=None, help="game steps per stage")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, metavar="RUN_DIR")
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                   help="settings (fields of SetTrainSettings; YAML values)")  # fmt: skip
    p.add_argument("--resume", action="store_true", help="continue from the newest checkpoint")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default: 1)")
    return p


def settings_from_args(args: argparse.Namespace) -> SetTrainSettings:
    """The run's settings: the defaults, the named options, then ``--set``."""
    s = SetTrainSettings(scenario=args.scenario, agents=list(args.agents), steps=args.steps,
                         seed=args.seed)  # fmt: skip
    if args.stage_steps is not None:
        s.stage_steps = args.stage_steps
    _parse_set(args.set, s)
    s.check()
    return s


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status (2 for bad arguments)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    torch.set_num_threads(max(1, args.threads))
    out = Path(args.out)
    try:
        settings = settings_from_args(args)
        if args.resume and (out / "config.yaml").exists():
            saved = yaml.safe_load((out / "config.yaml").read_text())["settings"]
            saved["steps"] = settings.steps  # --steps may extend a resumed run
            settings = SetTrainSettings(**saved)
        trainer = SetTrainer(settings, out)
        command = " ".join(["python -m relay_gym.training.set_train", *(argv or sys.argv[1:])])
        trainer.prepare(args.resume, command)
    except ValueError as exc:
        parser.exit(2, f"set_train: error: {exc}\n")
    return trainer.run()


if __name__ == "__main__":
    raise SystemExit(main())
