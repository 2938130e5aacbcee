"""Training with Stable-Baselines3: PPO, A2C (on-policy), SAC, TD3 (off-policy).

Views (``settings.view``):

* ``slot``: :class:`~relay_gym.training.envs.TrainingSlotVecEnv`, one slot per drone and one
  policy shared by all drones (parameter-shared independent learners). ``critic: global``
  (PPO, A2C) trains :class:`~relay_gym.training.policies.GlobalCriticPolicy` on slots that carry
  the global state after the drone's observation: the actor reads the drone's observation, the
  critic the global state (MAPPO in SB3 terms).
* ``game``: :class:`~relay_gym.training.envs.TrainingGameVecEnv`, one slot per game, the global
  state in and the joint action out (a centralized policy).

``observation: set`` (slot view, ``critic: local``) trains a team-size-invariant model: the
policy reads each slot's set row through :class:`~relay_gym.training.set_sb3.
SetFeaturesExtractor` (shared by actor and critic; ``hyperparams.policy_kwargs.
features_extractor_kwargs`` sets its ``hidden``, ``embed`` and ``nearest``), and its files say
``team_size_invariant: true``, so relay-eval plays them at any K of the scenario.

``steps`` counts game steps: SB3's ``total_timesteps`` is ``steps * K`` in the slot view (SB3
counts slots) and ``steps`` in the game view. The training progress given to the aids is game
steps done / ``steps``. The training game is the scenario with K drones at C_time =
``settings.horizon_factor`` (default 1.0).

TensorBoard (``RUN_DIR/tb``): SB3's own scalars, ``rollout/success_rate`` (SB3, from
``info["is_success"]``), ``rollout/V_mean``, ``rollout/T_del_mean``, ``rollout/D_tot_mean`` (the
last 100 episodes' true game metrics), ``train/shaping_on``, ``train/curriculum_progress``
(:meth:`relay_gym.training.monitor.RunMonitor.aid_scalars`), ``train/game_steps``, and every
``eval.every`` game steps ``eval/success_rate``, ``eval/V_mean``, ``eval/V_over_baseline``
(:mod:`relay_gym.training.heldout`) with the actor's ``actor/entropy``, ``actor/p_stay_mean``,
``actor/p_stay_std`` and ``actor/state_dependence`` on the same states
(:mod:`relay_gym.training.actor_diagnostics`); the best of these by ``eval/V_mean`` is
``RUN_DIR/best_model.zip``.

Resume: the newest checkpoint that loads (broken ones are set aside and named) is loaded with
its step counter (``num_timesteps``); TensorBoard events logged after it are purged, SB3
continues the same TensorBoard run (``reset_num_timesteps=False``) and the schedules continue
from the step counter. A checkpoint at ``steps`` already finishes the run without training.
Off-policy replay buffers are not checkpointed: a resumed SAC/TD3 run refills its buffer.
"""

from __future__ import annotations

import inspect
import sys
import time
import warnings
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from relay_gym.core.config import RelayConfig
from relay_gym.training.envs import training_vec_env
from relay_gym.training.monitor import RunMonitor
from relay_gym.training.run import GracefulStop, RunFolder, StepBar, iter_loadable
from relay_gym.training.settings import RunSettings

#: relay-train algorithm name -> SB3 class name.
SB3_ALGOS = {"ppo": "PPO", "a2c": "A2C", "sac": "SAC", "td3": "TD3"}
ON_POLICY = ("ppo", "a2c")
#: Hyperparameters that may be given as ``"lin_<start>"`` (rl-zoo3's notation): a value falling
#: linearly from ``start`` to 0 over the training (SB3's ``LinearSchedule``).
SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")
#: rl-zoo3's exploration-noise keys of the off-policy learners: ``noise_type`` (one of
#: :data:`NOISE_TYPES`) and ``noise_std`` (the noise's standard deviation per action component,
#: in the action units of SPEC.md, "Actions": [-1, 1]); they become SB3's ``action_noise``.
NOISE_KEYS = ("noise_type", "noise_std")
NOISE_TYPES = ("normal", "ornstein-uhlenbeck")


def sb3_class(algo: str) -> Any:
    """The SB3 class of a relay-train algorithm name."""
    import stable_baselines3 as sb3

    return getattr(sb3, SB3_ALGOS[algo])


def training_config(settings: RunSettings) -> RelayConfig:
    """The training game: the scenario with K drones at C_time ``settings.horizon_factor``."""
    return RelayConfig.for_scenario(
        settings.scenario, n_agents=settings.agents, horizon_factor=settings.horizon_factor
    )


def model_meta(settings: RunSettings, config: RelayConfig) -> dict[str, Any]:
    """The harness metadata fields of the models this run writes."""
    slot = settings.view == "slot"
    return {
        "view": settings.view,
        "scenario": config.scenario,
        "n_agents": config.n_agents,
        "observation": settings.observation if slot else "global",
        "with_global_state": slot and settings.critic == "global",
        "action_type": settings.action_type,
        "horizon_factor": config.horizon_factor,
    }


# ---------------------------------------------------------------------------- checks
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


def sb3_hyperparams(settings: RunSettings) -> dict[str, Any]:
    """The keyword arguments of the SB3 class for ``settings.hyperparams``, checked against the
    class's signature: unknown names, a string where the class's default is a number, a
    malformed ``lin_`` schedule are ``ValueError``; an integral float for an integer parameter
    is made an int. ``policy_kwargs`` stays a mapping."""
    cls = sb3_class(settings.algo)
    params = inspect.signature(cls.__init__).parameters
    set_here = ("self", "policy", "env", "seed", "device", "verbose", "tensorboard_log",
                "_init_setup_model")  # fmt: skip
    allowed = sorted(n for n in params if n not in set_here)
    out: dict[str, Any] = {}
    hyperparams = settings.hyperparams_copy()
    noise = {k: hyperparams.pop(k) for k in NOISE_KEYS if k in hyperparams}
    if noise:
        out["action_noise"] = _noise_spec(settings.algo, noise)
    for name, value in hyperparams.items():
        if name == "action_noise":
            raise ValueError(
                "hyperparams.action_noise: give hyperparams.noise_type and "
                "hyperparams.noise_std instead (rl-zoo3's keys)"
            )
        if name not in allowed:
            raise ValueError(
                f"hyperparams.{name}: not an argument of SB3's {cls.__name__} (hyperparams for "
                f"{cls.__name__}: allowed: {', '.join(allowed)})"
            )
        default = params[name].default
        numeric = isinstance(default, (int, float)) and not isinstance(default, bool)
        if name in SCHEDULED and isinstance(value, str):
            out[name] = linear_schedule_of(name, value)
            continue
        if numeric and (isinstance(value, (str, bool)) or value is None):
            raise ValueError(
                f"hyperparams.{name}: got {value!r}; expected a number (SB3's {cls.__name__} "
                f"default is {default!r})"
            )
        if isinstance(default, int) and not isinstance(default, bool) and isinstance(value, float):
            if not value.is_integer():
                raise ValueError(f"hyperparams.{name}: got {value!r}; expected an integer")
            value = int(value)
        if name == "policy_kwargs" and value is not None and not isinstance(value, dict):
            raise ValueError(f"hyperparams.policy_kwargs: got {value!r}; expected a mapping")
        out[name] = value
    return out


def _noise_spec(algo: str, noise: dict[str, Any]) -> tuple[str, float]:
    """(type, std) of rl-zoo3's ``noise_type`` / ``noise_std``; ``ValueError`` when they are
    incomplete, malformed, or given to an algorithm without exploration noise."""
    if algo in ON_POLICY:
        raise ValueError(f"hyperparams.noise_type / noise_std: only for sac and td3, not {algo}")
    kind, std = noise.get("noise_type"), noise.get("noise_std")
    if kind not in NOISE_TYPES:
        raise ValueError(
            f"hyperparams.noise_type: got {kind!r}; allowed: {', '.join(NOISE_TYPES)} "
            "(with hyperparams.noise_std)"
        )
    if isinstance(std, bool) or not isinstance(std, (int, float)) or not std > 0:
        raise ValueError(f"hyperparams.noise_std: got {std!r}; expected a number > 0")
    return str(kind), float(std)


def action_noise_of(spec: tuple[str, float], action_dim: int) -> Any:
    """SB3's action noise for ``(type, std)``: zero-mean, ``std`` in every action component."""
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kind, std = spec
    cls = NormalActionNoise if kind == "normal" else OrnsteinUhlenbeckActionNoise
    return cls(mean=np.zeros(action_dim), sigma=np.full(action_dim, std))


def check(settings: RunSettings) -> None:
    """``ValueError`` for settings SB3 cannot train; builds the model once on a one-game env
    (no files written), so bad hyperparameter names and values fail here, before the run
    folder is touched."""
    algo = settings.algo
    if algo in ("sac", "td3") and settings.action_type != "continuous":
        raise ValueError(
            f"--algo {algo} needs --action-type continuous (SB3's {SB3_ALGOS[algo]} has no "
            "discrete actions)"
        )
    if settings.critic == "global":
        if algo not in ON_POLICY:
            raise ValueError(f"--critic global: only for ppo and a2c, got --algo {algo}")
        if settings.view != "slot":
            raise ValueError(
                "--critic global: only for --view slot (the game view's critic already sees "
                "the global state)"
            )
    if settings.observation == "set" and (settings.view != "slot" or settings.critic != "local"):
        raise ValueError(
            "observation: 'set' needs --view slot and --critic local (the global state's "
            "length depends on K; the set encoder is shared by the actor and the critic)"
        )
    if settings.warm_start is not None and settings.view != "slot":
        raise ValueError(
            "warm_start: only on the slot view (the defaults table's PPO and A2C entries set "
            "it: with --view game, add --set warm_start=null)"
        )
    hp = sb3_hyperparams(settings)
    if "buffer_size" in hp and isinstance(hp["buffer_size"], int) and hp["buffer_size"] > 1000:
        hp["buffer_size"] = 1000  # the check need not allocate the real buffer
    config = training_config(settings)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. batch sizes that suit n_games, not one game
            env = _make_env(settings, config, n_games=1, seed=0)
            _construct(settings, env, hp, tensorboard_log=None)
    except ValueError:
        raise
    except Exception as exc:  # noqa: BLE001 - SB3's asserts and type errors, in one line
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"hyperparams for {SB3_ALGOS[algo]}: {msg}") from None


# ---------------------------------------------------------------------------- model
def _make_env(settings: RunSettings, config: RelayConfig, n_games: int, seed: int) -> Any:
    return training_vec_env(
        settings.view, n_games, config, action_type=settings.action_type, aids=settings.aids,
        observation=settings.observation,
        with_global_state=settings.view == "slot" and settings.critic == "global", seed=seed,
    )  # fmt: skip


def _construct(settings: RunSettings, env: Any, hp: dict[str, Any], tensorboard_log: str | None
               ) -> Any:  # fmt: skip
    from relay_gym.training.policies import GlobalCriticPolicy

    hp = dict(hp)
    if isinstance(hp.get("action_noise"), tuple):
        hp["action_noise"] = action_noise_of(hp["action_noise"], int(env.action_space.shape[0]))
    policy_kwargs = dict(hp.pop("policy_kwargs", None) or {})
    policy: Any = "MlpPolicy"
    if settings.critic == "global":
        policy = GlobalCriticPolicy
        policy_kwargs["agent_obs_size"] = int(env.agent_obs_size)
    if settings.observation == "set":
        policy_kwargs = set_extractor_kwargs(policy_kwargs, env.config)
    try:
        return sb3_class(settings.algo)(policy, env, seed=settings.seed, device="cpu", verbose=0,
                                        tensorboard_log=tensorboard_log,
                                        policy_kwargs=policy_kwargs, **hp)  # fmt: skip
    except TypeError as exc:
        raise ValueError(f"hyperparams for {SB3_ALGOS[settings.algo]}: {exc}") from None


def set_extractor_kwargs(policy_kwargs: dict[str, Any], config: RelayConfig) -> dict[str, Any]:
    """``policy_kwargs`` with the set features extractor
    (:class:`~relay_gym.training.set_sb3.SetFeaturesExtractor`) for ``config``'s scenario; the
    given ``features_extractor_kwargs`` (``hidden``, ``embed``, ``nearest``) override its
    defaults. ``ValueError`` for another extractor class or an unknown extractor key."""
    from relay_gym.training.set_sb3 import SetFeaturesExtractor, set_policy_kwargs

    if policy_kwargs.get("features_extractor_class", SetFeaturesExtractor) is not (
        SetFeaturesExtractor
    ):
        raise ValueError("hyperparams.policy_kwargs.features_extractor_class: observation 'set' "
                         "uses the set features extractor")  # fmt: skip
    given = dict(policy_kwargs.get("features_extractor_kwargs") or {})
    fixed = ("self", "observation_space", "jammer", "directional")  # from the space and config
    allowed = [n for n in inspect.signature(SetFeaturesExtractor.__init__).parameters
               if n not in fixed]  # fmt: skip
    unknown = sorted(set(given) - set(allowed))
    if unknown:
        raise ValueError(f"hyperparams.policy_kwargs.features_extractor_kwargs: unknown keys "
                         f"{unknown}; allowed: {', '.join(allowed)}")  # fmt: skip
    out = {**policy_kwargs, **set_policy_kwargs(config)}
    out["features_extractor_kwargs"] = {**out["features_extractor_kwargs"], **given}
    return out


def build_model(settings: RunSettings, env: Any, run: RunFolder) -> Any:
    """A new SB3 model for ``settings`` on ``env`` (TensorBoard under ``run.tb``)."""
    return _construct(settings, env, sb3_hyperparams(settings), str(run.tb))


def save_model(model: Any, env: Any, path: Path, extra: dict) -> Path:
    """Save ``model`` with the harness metadata, read from its training ``env``, atomically
    (:func:`relay_gym.evaluation.sb3_models.save_sb3_model`)."""
    from relay_gym.evaluation.sb3_models import save_sb3_model

    return save_sb3_model(model, path, env, extra=extra)


def warm_start(model: Any, env: Any, config: RelayConfig, settings: RunSettings) -> None:
    """Pretrain a new slot-view model (PPO, A2C: actor likelihood and critic; SAC, TD3: actor
    regression and Q heads) on an expert's demonstrations
    (:mod:`relay_gym.training.imitation`), as ``settings.warm_start`` says."""
    from relay_gym.training.imitation import (
        WARM_START_SEED_OFFSET,
        baseline_demonstrations,
        pretrain_actor_critic,
        pretrain_off_policy,
    )

    ws = settings.warm_start
    if ws is None:
        return
    if settings.view != "slot":
        raise ValueError("warm_start: only on the slot view")
    t0 = time.perf_counter()
    seed = settings.seed + WARM_START_SEED_OFFSET
    demos = baseline_demonstrations(config, env.observation_spec, ws.n_states, seed,
                                    expert=ws.expert)  # fmt: skip
    fit = {"epochs": ws.epochs, "batch_size": ws.batch_size,
           "learning_rate": ws.learning_rate, "seed": settings.seed}  # fmt: skip
    if settings.algo in ON_POLICY:
        losses = pretrain_actor_critic(model.policy, demos, log_std=ws.log_std, **fit)
    else:
        losses = pretrain_off_policy(model, demos, **fit)
    print(f"relay-train: warm start on {len(demos)} {ws.expert} (drone, step) rows in "
          f"{time.perf_counter() - t0:.0f} s; actor loss {losses['actor']:.3f}, critic loss "
          f"{losses['critic']:.4f}", file=sys.stderr)  # fmt: skip


# ---------------------------------------------------------------------------- the run
class RelayCallback(BaseCallback):
    """Schedules, relay scalars, checkpoints, periodic evaluation and the stop request of one
    SB3 run; the bookkeeping is the :class:`RunMonitor`'s."""

    def __init__(self, trainer: SB3Run) -> None:
        super().__init__(verbose=0)
        self.t = trainer
        self.episodes: deque[dict] = deque(maxlen=100)

    def _on_training_start(self) -> None:
        self.t.env.set_progress(self.t.monitor.progress(self.t.game_steps(self.model)))

    def _on_step(self) -> bool:
        t = self.t
        g = t.game_steps(self.model)
        t.monitor.advance(g)
        t.env.set_progress(t.monitor.progress(g))
        infos, dones = self.locals.get("infos", []), self.locals.get("dones", [])
        for i in np.flatnonzero(dones):
            if i % t.spg == 0 and "episode_metrics" in infos[i]:
                self.episodes.append(infos[i]["episode_metrics"])
        t.bar.update_to(min(g, t.settings.steps))
        if t.monitor.checkpoint_due(g):
            t.save_checkpoint(self.model)
        if t.monitor.eval_due(g):
            t.evaluate(self.model, self.logger.record)
            self.logger.dump(self.model.num_timesteps)
        return not t.stop.requested

    def _on_rollout_end(self) -> None:
        log = self.logger.record
        if self.episodes:
            for name in ("V", "T_del", "D_tot"):
                log(f"rollout/{name}_mean", float(np.mean([e[name] for e in self.episodes])))
        g = self.t.game_steps(self.model)
        for tag, value in self.t.monitor.aid_scalars(g).items():
            log(tag, value)
        log("train/game_steps", g)


class SB3Run:
    """One SB3 training run in a run folder (:func:`train`)."""

    def __init__(self, settings: RunSettings, run: RunFolder, progress_bar: bool) -> None:
        self.settings, self.run = settings, run
        self.config = training_config(settings)
        self.spg = self.config.n_agents if settings.view == "slot" else 1
        self.meta = model_meta(settings, self.config)
        self.progress_bar = progress_bar
        self.env: Any = None
        self.monitor: RunMonitor = RunMonitor(run, settings)
        self.stop = GracefulStop()
        self.bar: StepBar | None = None
        self.evaluation: Any = None
        if settings.eval.n_states > 0:
            from relay_gym.training.heldout import HeldoutEvaluation

            ev = settings.eval
            self.evaluation = HeldoutEvaluation(self.config, ev.n_states, ev.seed)

    def game_steps(self, model: Any) -> int:
        return int(model.num_timesteps // self.spg)

    def save_checkpoint(self, model: Any) -> Path:
        g = self.game_steps(model)
        self.monitor.advance(g)
        path = save_model(model, self.env, self.run.checkpoint_path(g), self.monitor.extra())
        self.monitor.checkpoint_done(g)
        return path

    def evaluate(self, model: Any, log: Any = None) -> dict[str, float]:
        from relay_gym.evaluation.sb3_models import SB3Policy

        g = self.game_steps(model)
        policy = SB3Policy(model, dict(self.meta), self.evaluation.config)
        res = self.evaluation.evaluate(policy)
        if log is not None:
            for name in ("success_rate", "V_mean", "V_over_baseline"):
                log(f"eval/{name}", res[name])
            for name, value in self.evaluation.actor_scalars(policy).items():
                log(f"actor/{name}", value)
        if self.monitor.record_eval(g, res["V_mean"]):
            save_model(model, self.env, self.run.model_file("best", ".zip"),
                       {**self.monitor.extra(), "eval": res})  # fmt: skip
        return res

    def load_newest(self) -> Any:
        """The newest checkpoint that loads (``ValueError`` if none does)."""
        cls = sb3_class(self.settings.algo)
        candidates = self.run.checkpoint_files("step", ".zip")
        for steps, path, model in iter_loadable(
            candidates, lambda p: cls.load(str(p), device="cpu", tensorboard_log=str(self.run.tb)),
            self.run,
        ):  # fmt: skip
            print(f"relay-train: resuming {self.run.path} from {path.name} ({steps} game steps)",
                  file=sys.stderr)  # fmt: skip
            return model
        raise ValueError(
            f"--resume: no checkpoint in {str(self.run.checkpoints)!r} loads "
            f"({len(candidates)} tried)"
        )

    def train(self, resume: bool) -> int:
        s = self.settings
        model = self.load_newest() if resume else None
        start = self.game_steps(model) if model is not None else 0
        self.monitor = RunMonitor(self.run, s, start=start)
        self.env = _make_env(s, self.config, s.n_games, seed=s.seed + start)
        if model is not None:
            self.run.purge_events_after(int(model.num_timesteps))
            model.set_env(self.env)
        else:
            model = build_model(s, self.env, self.run)
            warm_start(model, self.env, self.config, s)
        self.monitor.set_running(start)
        remaining = s.steps * self.spg - int(model.num_timesteps)
        self.bar = StepBar(s.steps, start, self.progress_bar)
        with self.stop:
            cb = RelayCallback(self)
            if remaining > 0:
                model.learn(total_timesteps=remaining, callback=cb,
                            reset_num_timesteps=not resume, tb_log_name=s.algo,
                            progress_bar=False)  # fmt: skip
                log = model.logger.record
            else:
                log = None
            self.bar.close()
            g = self.game_steps(model)
            if g > start or not self.run.checkpoint_path(g).exists():
                self.save_checkpoint(model)
            if self.stop.requested:
                return self.monitor.interrupted(g)
            if self.evaluation is not None:
                self.evaluate(model, log)  # the final model's numbers (and best if best)
                if log is not None:
                    model.logger.dump(model.num_timesteps)
            final = save_model(model, self.env, self.run.model_file("final", ".zip"),
                               self.monitor.extra())  # fmt: skip
            return self.monitor.finished(g, f"finished {g} game steps; final model {final}")


def train(settings: RunSettings, run: RunFolder, options: Any) -> int:
    """relay-train's trainer for ppo, a2c, sac, td3: train (or resume, with
    ``options.resume``) the run of ``settings`` in the locked ``run``; the exit status."""
    return SB3Run(settings, run, options.progress_bar).train(options.resume)
