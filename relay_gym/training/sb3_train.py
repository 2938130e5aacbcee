"""Training with Stable-Baselines3: PPO, A2C (on-policy), SAC, TD3 (off-policy).

Views (``settings["view"]``):

* ``slot``: :class:`~relay_gym.training.envs.TrainingSlotVecEnv`, one slot per drone and one
  policy shared by all drones (parameter-shared independent learners). ``critic: global``
  (PPO, A2C) trains :class:`~relay_gym.training.policies.GlobalCriticPolicy` on slots that carry
  the global state after the drone's observation: the actor reads the drone's observation, the
  critic the global state (MAPPO in SB3 terms).
* ``game``: :class:`~relay_gym.training.envs.TrainingGameVecEnv`, one slot per game, the global
  state in and the joint action out (a centralized policy).

``steps`` counts game steps: SB3's ``total_timesteps`` is ``steps * K`` in the slot view (SB3
counts slots) and ``steps`` in the game view. The training progress given to the aids is game
steps done / ``steps``.

TensorBoard (``RUN_DIR/tb``): SB3's own scalars, ``rollout/success_rate`` (SB3, from
``info["is_success"]``), ``rollout/V_mean``, ``rollout/T_del_mean``, ``rollout/D_tot_mean`` (the
last 100 episodes' true game metrics), ``train/shaping_on``, ``train/curriculum_progress``
(fraction of the curriculum's widening done; 1 when it is off or over), ``train/game_steps``,
and every ``eval.every`` game steps ``eval/success_rate``, ``eval/V_mean``,
``eval/V_over_baseline`` (:mod:`relay_gym.training.heldout`); the best of these by ``eval/V_mean``
is ``RUN_DIR/best_model.zip``.

Resume: the newest checkpoint is loaded with its step counter (``num_timesteps``), SB3
continues the same TensorBoard run (``reset_num_timesteps=False``) and the schedules continue
from the step counter. Off-policy replay buffers are not checkpointed: a resumed SAC/TD3 run
refills its buffer (``learning_starts`` steps of its current policy are not re-waited).
"""

from __future__ import annotations

import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.training.aids import TrainingAids
from relay_gym.training.envs import training_vec_env
from relay_gym.training.run import GracefulStop, RunFolder, StepBar
from relay_gym.training.settings import TrainArgs

#: relay-train algorithm name -> SB3 class name.
SB3_ALGOS = {"ppo": "PPO", "a2c": "A2C", "sac": "SAC", "td3": "TD3"}
ON_POLICY = ("ppo", "a2c")
#: Exit status after SIGINT / SIGTERM (a checkpoint was written).
INTERRUPTED = 130


def training_config(settings: dict[str, Any]) -> RelayConfig:
    """The training game: the scenario with K drones at the training horizon C_time = 1.0."""
    return RelayConfig.for_scenario(
        settings["scenario"], n_agents=settings["agents"], horizon_factor=1.0
    )


def check_sb3_settings(settings: dict[str, Any]) -> None:
    """``ValueError`` for combinations SB3 cannot train."""
    algo = settings["algo"]
    if algo in ("sac", "td3") and settings["action_type"] != "continuous":
        raise ValueError(
            f"--algo {algo} needs --action-type continuous (SB3's {SB3_ALGOS[algo]} has no "
            "discrete actions)"
        )
    if settings["critic"] == "global":
        if algo not in ON_POLICY:
            raise ValueError(f"--critic global: only for ppo and a2c, got --algo {algo}")
        if settings["view"] != "slot":
            raise ValueError(
                "--critic global: only for --view slot (the game view's critic already sees "
                "the global state)"
            )


def model_meta(settings: dict[str, Any], config: RelayConfig) -> dict[str, Any]:
    """The harness metadata fields of the models this run writes."""
    slot = settings["view"] == "slot"
    return {
        "view": settings["view"],
        "scenario": config.scenario,
        "n_agents": config.n_agents,
        "observation": settings["observation"] if slot else "global",
        "with_global_state": slot and settings["critic"] == "global",
        "action_type": settings["action_type"],
        "horizon_factor": config.horizon_factor,
    }


def save_model(model: Any, env: Any, path: Path, extra: dict) -> Path:
    """Save ``model`` with the harness metadata, read from its training ``env``
    (:func:`relay_gym.evaluation.sb3_models.save_sb3_model`)."""
    from relay_gym.evaluation.sb3_models import save_sb3_model

    return save_sb3_model(model, path, env, extra=extra)


def _make_callback(**kw: Any) -> Any:
    """The SB3 callback of a run (its class is made here so importing this module needs no
    SB3)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class _Callback(BaseCallback):
        """Schedules, relay scalars, checkpoints, periodic evaluation, stop on signal."""

        def __init__(self, run: RunFolder, env: Any, settings: dict, meta: dict, spg: int,
                     stop: GracefulStop, bar: StepBar, evaluation: Any) -> None:  # fmt: skip
            super().__init__(verbose=0)
            self.run, self.env, self.settings, self.meta = run, env, settings, meta
            self.spg, self.stop, self.bar, self.evaluation = spg, stop, bar, evaluation
            self.total = int(settings["steps"])
            self.episodes: deque[dict] = deque(maxlen=100)
            self.aids = TrainingAids.from_dict(settings["aids"])
            self.best_v = -np.inf
            best = run.status().get("best_eval_V")
            if best is not None:
                self.best_v = float(best)
            self.next_ckpt = self.next_eval = 0
            self.t0 = time.time()

        def game_steps(self) -> int:
            return int(self.model.num_timesteps // self.spg)

        def _progress(self) -> float:
            return min(self.game_steps() / self.total, 1.0)

        def _on_training_start(self) -> None:
            g = self.game_steps()
            every_c, every_e = self.settings["checkpoint_every"], self.settings["eval"]["every"]
            self.next_ckpt = (g // every_c + 1) * every_c
            self.next_eval = (g // every_e + 1) * every_e if g > 0 else every_e
            self.env.set_progress(self._progress())

        def _on_step(self) -> bool:
            g = self.game_steps()
            self.env.set_progress(self._progress())
            infos, dones = self.locals.get("infos", []), self.locals.get("dones", [])
            for i in np.flatnonzero(dones):
                if i % self.spg == 0 and "episode_metrics" in infos[i]:
                    self.episodes.append(infos[i]["episode_metrics"])
            self.bar.update_to(min(g, self.total))
            if g >= self.next_ckpt:
                self.save_checkpoint()
                self.next_ckpt += self.settings["checkpoint_every"]
            if g >= self.next_eval and self.evaluation is not None:
                self.run_evaluation()
                while self.next_eval <= g:
                    self.next_eval += self.settings["eval"]["every"]
            return not self.stop.requested

        def _on_rollout_end(self) -> None:
            self.record_scalars()

        def record_scalars(self) -> None:
            p = self._progress()
            log = self.logger.record
            if self.episodes:
                for name in ("V", "T_del", "D_tot"):
                    log(f"rollout/{name}_mean", float(np.mean([e[name] for e in self.episodes])))
            bonus, cur = self.aids.bonus, self.aids.curriculum
            log("train/shaping_on", float(bonus is not None and bonus.active(p)))
            if cur is None or cur.share == 0:
                cur_p = 1.0
            else:
                cur_p = min(p / cur.share, 1.0)
            log("train/curriculum_progress", cur_p)
            log("train/game_steps", self.game_steps())

        def extra(self) -> dict[str, Any]:
            return {"game_steps": self.game_steps(), "seed": self.settings["seed"],
                    "algo": self.settings["algo"], "run_dir": str(self.run.path),
                    "wall_s": round(time.time() - self.t0, 1)}  # fmt: skip

        def save_checkpoint(self) -> Path:
            path = self.run.checkpoint_path(self.game_steps())
            save_model(self.model, self.env, path, self.extra())
            self.run.set_status("running", self.game_steps(), best_eval_V=_finite(self.best_v))
            return path

        def run_evaluation(self) -> dict[str, float]:
            from relay_gym.evaluation.sb3_models import SB3Policy

            policy = SB3Policy(self.model, dict(self.meta), self.evaluation.config)
            res = self.evaluation.evaluate(policy)
            for name in ("success_rate", "V_mean", "V_over_baseline"):
                self.logger.record(f"eval/{name}", res[name])
            if res["V_mean"] > self.best_v:
                self.best_v = res["V_mean"]
                extra = {**self.extra(), "eval": res}
                save_model(self.model, self.env, self.run.best_model, extra)
            self.logger.dump(self.model.num_timesteps)
            return res

    return _Callback(**kw)


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


#: Hyperparameters that may be given as ``"lin_<start>"`` (rl-zoo3's notation): a value falling
#: linearly from ``start`` to 0 over the training (SB3's ``LinearSchedule``).
SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")


def linear_schedule_of(name: str, value: Any) -> Any:
    """``value``, or SB3's ``LinearSchedule(start, 0, 1)`` for ``"lin_<start>"`` in a scheduled
    hyperparameter; ``ValueError`` for a malformed one."""
    if not (isinstance(value, str) and value.startswith("lin_")):
        return value
    if name not in SCHEDULED:
        raise ValueError(f"hyperparams.{name}: {value!r}; lin_ schedules only for {SCHEDULED}")
    try:
        start = float(value[4:])
    except ValueError:
        raise ValueError(f"hyperparams.{name}: got {value!r}; expected lin_<number>") from None
    from stable_baselines3.common.utils import LinearSchedule

    return LinearSchedule(start, 0.0, 1.0)


def build_model(settings: dict[str, Any], env: Any, run: RunFolder) -> Any:
    """A new SB3 model for ``settings`` on ``env`` (TensorBoard under ``run.tb``)."""
    import stable_baselines3 as sb3

    from relay_gym.training.policies import GlobalCriticPolicy

    cls = getattr(sb3, SB3_ALGOS[settings["algo"]])
    hp = {k: linear_schedule_of(k, v) for k, v in settings["hyperparams"].items()}
    policy_kwargs = dict(hp.pop("policy_kwargs", None) or {})
    policy: Any = "MlpPolicy"
    if settings["critic"] == "global":
        policy = GlobalCriticPolicy
        policy_kwargs["agent_obs_size"] = int(env.agent_obs_size)
    try:
        return cls(policy, env, seed=settings["seed"], device="cpu", verbose=0,
                   tensorboard_log=str(run.tb), policy_kwargs=policy_kwargs, **hp)  # fmt: skip
    except TypeError as exc:
        raise ValueError(f"hyperparams for {cls.__name__}: {exc}") from None


#: Offset of the warm start's demonstration states from the run's seed (they are training
#: states: neither the fixed evaluation sets nor the held-out evaluation states).
WARM_START_SEED_OFFSET = 1_000_003


def warm_start(model: Any, env: Any, config: RelayConfig, settings: dict[str, Any]) -> None:
    """Pretrain a new slot-view model (PPO, A2C: actor likelihood and critic; SAC, TD3: actor
    regression and Q heads) on an expert's demonstrations
    (:mod:`relay_gym.training.imitation`), as ``settings["warm_start"]`` says: ``expert``
    ("baseline" or "planner"), ``n_states`` (demonstration episodes), ``epochs``,
    ``batch_size``, ``learning_rate``, ``log_std``."""
    from relay_gym.training.imitation import (
        baseline_demonstrations,
        pretrain_actor_critic,
        pretrain_off_policy,
    )

    if settings["view"] != "slot":
        raise ValueError("warm_start: only on the slot view")
    ws = {"expert": "baseline", "n_states": 4000, "epochs": 10, "batch_size": 4096,
          "learning_rate": 1e-3, "log_std": -1.0, **settings["warm_start"]}  # fmt: skip
    t0 = time.perf_counter()
    seed = int(settings["seed"]) + WARM_START_SEED_OFFSET
    demos = baseline_demonstrations(
        config, env.observation_spec, int(ws["n_states"]), seed, expert=str(ws["expert"])
    )
    fit = {"epochs": int(ws["epochs"]), "batch_size": int(ws["batch_size"]),
           "learning_rate": float(ws["learning_rate"]), "seed": int(settings["seed"])}  # fmt: skip
    if settings["algo"] in ON_POLICY:
        losses = pretrain_actor_critic(model.policy, demos, log_std=ws["log_std"], **fit)
    else:
        losses = pretrain_off_policy(model, demos, **fit)
    print(f"relay-train: warm start on {len(demos)} {ws['expert']} (drone, step) rows in "
          f"{time.perf_counter() - t0:.0f} s; actor loss {losses['actor']:.3f}, critic loss "
          f"{losses['critic']:.4f}", file=sys.stderr)  # fmt: skip


def train(args: TrainArgs, settings: dict[str, Any], run: RunFolder) -> int:
    """Train (or resume) the SB3 run of ``settings`` in ``run``; returns the exit status."""
    import stable_baselines3 as sb3
    import torch

    check_sb3_settings(settings)
    torch.set_num_threads(1)  # small networks: threads only contend on a shared machine
    config = training_config(settings)
    slot = settings["view"] == "slot"
    spg = config.n_agents if slot else 1
    meta = model_meta(settings, config)
    aids = TrainingAids.from_dict(settings["aids"])
    latest = run.latest_checkpoint() if args.resume else None
    env_seed = settings["seed"] + (latest[1] if latest else 0)
    env = training_vec_env(
        settings["view"], settings["n_games"], config, action_type=settings["action_type"],
        aids=aids, observation=settings["observation"], with_global_state=meta["with_global_state"],
        seed=env_seed,
    )  # fmt: skip
    if latest:
        cls = getattr(sb3, SB3_ALGOS[settings["algo"]])
        model = cls.load(str(latest[0]), env=env, device="cpu", tensorboard_log=str(run.tb))
        print(f"relay-train: resuming {run.path} from {latest[0].name} "
              f"({latest[1]} game steps)", file=sys.stderr)  # fmt: skip
    else:
        model = build_model(settings, env, run)
        if settings.get("warm_start"):
            warm_start(model, env, config, settings)
    total = int(settings["steps"]) * spg
    remaining = total - int(model.num_timesteps)
    evaluation = None
    if settings["eval"]["n_states"] > 0:
        from relay_gym.training.heldout import HeldoutEvaluation

        ev = settings["eval"]
        evaluation = HeldoutEvaluation(config, ev["n_states"], ev["seed"])
    bar = StepBar(int(settings["steps"]), int(model.num_timesteps // spg), args.progress_bar)
    with GracefulStop() as stop:
        cb = _make_callback(run=run, env=env, settings=settings, meta=meta, spg=spg, stop=stop,
                            bar=bar, evaluation=evaluation)  # fmt: skip
        run.set_status("running", int(model.num_timesteps // spg), best_eval_V=_finite(cb.best_v))
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=cb, reset_num_timesteps=latest is None,
                        tb_log_name=settings["algo"], progress_bar=False)  # fmt: skip
        bar.close()
        cb.save_checkpoint()
        if stop.requested:
            run.set_status("interrupted", cb.game_steps(), best_eval_V=_finite(cb.best_v))
            print(f"relay-train: interrupted at {cb.game_steps()} game steps; continue with "
                  f"--resume", file=sys.stderr)  # fmt: skip
            return INTERRUPTED
        if evaluation is not None:
            cb.run_evaluation()  # the final model's numbers (and best model if it is best)
        save_model(model, env, run.final_model, cb.extra())
        run.set_status("finished", cb.game_steps(), best_eval_V=_finite(cb.best_v))
    print(f"relay-train: finished {cb.game_steps()} game steps; final model {run.final_model}",
          file=sys.stderr)  # fmt: skip
    return 0
