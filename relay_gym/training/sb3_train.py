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
counts slots) and ``steps`` in the game view; on-policy runs train whole rollouts (the rounding
is printed at the start). The training progress given to the aids is game steps done /
``steps``. The training game is the scenario with K drones at C_time = ``settings.horizon_factor``
(default 1.0). The model trains on the run's device
(:func:`relay_gym.training.lifecycle.run_device`).

The run lifecycle (:mod:`relay_gym.training.lifecycle`: resume, warm start, evaluation,
checkpoints, best and final model, TensorBoard in game steps) drives an :class:`SB3Adapter`:
its checkpoints are the models ``checkpoints/step_<N>.zip`` (SB3 restores its step counter and
schedules from them), written, like the evaluations, when the model has trained on a rollout
(at the start of the next one, and after the last). SB3's own scalars go through its logger to
the lifecycle's writer (:class:`GameStepOutput`), with ``rollout/success_rate`` (from
``info["is_success"]``), ``rollout/V_mean``, ``rollout/T_del_mean`` and ``rollout/D_tot_mean``
(the last 100 episodes' true game metrics). Off-policy replay buffers are not checkpointed: a
resumed SAC/TD3 run refills its buffer.

Warm start (:func:`imitate`): PPO and A2C fit the actions' likelihood and the critic, SAC and TD3
the actor's action and the Q heads, to the expert's (drone, step) rows.
"""

from __future__ import annotations

import warnings
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import KVWriter

from relay_gym.core.config import RelayConfig
from relay_gym.training.aids import resume_batch
from relay_gym.training.algorithms import algorithm_record
from relay_gym.training.envs import training_vec_env
from relay_gym.training.run import RunFolder
from relay_gym.training.sb3_config import (
    action_noise_of,
    sb3_algorithms,
    sb3_class,
    sb3_hyperparams,
    set_extractor_kwargs,
)
from relay_gym.training.settings import RunSettings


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


def check(settings: RunSettings) -> None:
    """``ValueError`` for settings SB3 cannot train (the registry's checks, action types among
    them, ran before: :func:`relay_gym.training.frameworks.check_settings`); builds the model
    once on a one-game env (no files written), so bad hyperparameter names and values fail
    here, before the run folder is touched."""
    algo = settings.algo
    if settings.critic == "global":
        if not algorithm_record(algo).on_policy:
            raise ValueError(f"--critic global: only for {sb3_algorithms(True)}, got --algo {algo}")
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
        raise ValueError("warm_start: only on the slot view (with --view game, drop --warm-start)")
    hp = sb3_hyperparams(settings)
    if "buffer_size" in hp and isinstance(hp["buffer_size"], int) and hp["buffer_size"] > 1000:
        hp["buffer_size"] = 1000  # the check need not allocate the real buffer
    config = training_config(settings)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. batch sizes that suit n_games, not one game
            env = _make_env(settings, config, n_games=1, seed=0)
            _construct(settings, env, hp)
    except ValueError:
        raise
    except Exception as exc:  # noqa: BLE001 - SB3's asserts and type errors, in one line
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ValueError(f"hyperparams for {_class_name(algo)}: {msg}") from None


# ---------------------------------------------------------------------------- model
def _make_env(settings: RunSettings, config: RelayConfig, n_games: int, seed: int) -> Any:
    return training_vec_env(
        settings.view, n_games, config, action_type=settings.action_type, aids=settings.aids,
        observation=settings.observation,
        with_global_state=settings.view == "slot" and settings.critic == "global", seed=seed,
    )  # fmt: skip


def build_model(settings: RunSettings, env: Any, device: str = "cpu") -> Any:
    """A new SB3 model of ``settings`` on ``env`` (``ValueError`` for bad hyperparameters)."""
    return _construct(settings, env, sb3_hyperparams(settings), device)


def _construct(settings: RunSettings, env: Any, hp: dict[str, Any], device: str = "cpu") -> Any:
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
        return sb3_class(settings.algo)(policy, env, seed=settings.seed, device=device, verbose=0,
                                        policy_kwargs=policy_kwargs, **hp)  # fmt: skip
    except TypeError as exc:
        raise ValueError(f"hyperparams for {_class_name(settings.algo)}: {exc}") from None


def _class_name(algo: str) -> str:
    """The SB3 class's name of ``algo`` (``"PPO"``), from its record."""
    return algorithm_record(algo).library_class.split(":")[-1]


def save_model(model: Any, env: Any, path: Path, extra: dict) -> Path:
    """Save ``model`` with the harness metadata, read from its training ``env``, atomically
    (:func:`relay_gym.models.sb3.save_sb3_model`)."""
    from relay_gym.models.sb3 import save_sb3_model

    return save_sb3_model(model, path, env, extra=extra)


# ---------------------------------------------------------------------------- warm start
def _on_policy_loss(policy: Any) -> Any:
    """PPO's and A2C's imitation loss: -log pi(a | o) + 0.5 (V(o) - G)^2."""
    import torch as th

    def loss(d: Any) -> tuple[Any, dict[str, Any]]:
        values, log_prob, _ = policy.evaluate_actions(d.inputs["obs"], d.actions)
        actor = -log_prob.mean()
        critic = th.nn.functional.mse_loss(values.flatten(), d.returns)
        return actor + 0.5 * critic, {"actor": actor, "critic": critic}

    return loss


def _off_policy_loss(model: Any, stochastic: bool) -> Any:
    """SAC's and TD3's imitation loss: the actor's deterministic action to the expert's (mean
    squared error) plus every critic head to the expert's return from that (observation,
    action) on (the expert's Q); the critic loss is reported per head. ``stochastic``: the
    actor samples (its record's ``stochastic_actor``: SAC), its mean action is fitted."""
    import torch as th

    def loss(d: Any) -> tuple[Any, dict[str, Any]]:
        obs = d.inputs["obs"]
        pred = model.actor(obs, deterministic=True) if stochastic else model.actor(obs)
        actor = th.nn.functional.mse_loss(pred, d.actions)
        qs = model.critic(obs, d.actions)
        critic = sum(th.nn.functional.mse_loss(q.flatten(), d.returns) for q in qs)
        return actor + critic, {"actor": actor, "critic": critic / len(qs)}

    return loss


def imitate(model: Any, env: Any, config: RelayConfig, settings: RunSettings, ws: Any,
            seed: int) -> tuple[int, list[dict[str, float]]]:  # fmt: skip
    """Fit a new slot-view model to the expert's (drone, step) rows
    (:mod:`relay_gym.training.warm_start`): PPO and A2C by the actions' likelihood and the
    critic, then the Gaussian's log std set to ``ws.log_std``; SAC and TD3 by actor regression
    and Q heads, then the targets copied. Returns (rows, every epoch's losses)."""
    from relay_gym.training.warm_start import demonstrations, fit

    if settings.view != "slot":
        raise ValueError("warm_start: only on the slot view")
    spec = env.observation_spec

    def record(engine: Any, active: Any) -> dict[str, Any]:
        return {"obs": spec.observe(engine, active)}

    demos = demonstrations(config, ws.n_states, seed, ws.expert, record, spec.action_type,
                           per_drone=True).to(model.device)  # fmt: skip
    record = algorithm_record(settings.algo)
    on_policy = record.on_policy
    policy = model.policy
    loss = (_on_policy_loss(policy) if on_policy
            else _off_policy_loss(model, record.stochastic_actor))  # fmt: skip
    params = (policy.parameters() if on_policy else
              [*model.actor.parameters(), *model.critic.parameters()])  # fmt: skip
    policy.set_training_mode(True)
    history = fit([demos], loss, list(params), ws.epochs, ws.batch_size, ws.learning_rate,
                  settings.seed)  # fmt: skip
    import torch as th

    if on_policy and ws.log_std is not None and hasattr(policy, "log_std"):
        with th.no_grad():
            policy.log_std.fill_(ws.log_std)
    if not on_policy:
        model.critic_target.load_state_dict(model.critic.state_dict())
        if hasattr(model, "actor_target"):
            model.actor_target.load_state_dict(model.actor.state_dict())
    policy.set_training_mode(False)
    return len(demos), history


# ---------------------------------------------------------------------------- the adapter
class GameStepOutput(KVWriter):
    """SB3's logger output to the lifecycle's TensorBoard writer, SB3's step (drone slots in
    the slot view) turned into game steps."""

    def __init__(self, lifecycle: Any, slots_per_game_step: int) -> None:  # noqa: D107
        self.lifecycle, self.spg = lifecycle, slots_per_game_step

    def write(self, key_values: dict, key_excluded: dict, step: int = 0) -> None:  # noqa: D102
        for key, value in key_values.items():
            excluded = key_excluded.get(key) or ()
            if (
                "tensorboard" in excluded
                or key.startswith("time/")
                or isinstance(value, (bool, str))
            ):
                continue  # the lifecycle logs the time in game steps
            if isinstance(value, (int, float, np.integer, np.floating)):
                self.lifecycle.log(key, float(value), int(step) // self.spg)

    def close(self) -> None:
        pass


class RelayCallback(BaseCallback):
    """The SB3 side of the lifecycle: the aids' progress and the episodes' metrics every
    step, :meth:`relay_gym.training.lifecycle.Lifecycle.after_iteration` at the start of every
    rollout after the first (the model has then trained on the previous one) and after the
    last."""

    def __init__(self, adapter: SB3Adapter, lifecycle: Any) -> None:
        super().__init__(verbose=0)
        self.a, self.lifecycle = adapter, lifecycle
        self.episodes: deque[dict] = deque(maxlen=100)
        self._boundary = -1
        self._go = True

    def _on_training_start(self) -> None:
        self._boundary = self.a.game_steps()
        self.a.env.set_progress(self.lifecycle.progress(self._boundary))

    def _on_rollout_start(self) -> None:
        self.boundary()

    def boundary(self) -> None:
        """The model has trained on every rollout so far: the lifecycle's iteration end (once
        per game-step count; not after a stop)."""
        g = self.a.game_steps()
        if self._go and g > self._boundary:
            self._boundary = g
            self._go = self.lifecycle.after_iteration(g)

    def _on_step(self) -> bool:
        g = self.a.game_steps()
        self.a.env.set_progress(self.lifecycle.progress(g))
        infos, dones = self.locals.get("infos", []), self.locals.get("dones", [])
        for i in np.flatnonzero(dones):
            if i % self.a.spg == 0 and "episode_metrics" in infos[i]:
                self.episodes.append(infos[i]["episode_metrics"])
        self.lifecycle.tick(g)
        return self._go

    def _on_rollout_end(self) -> None:
        if self.episodes:
            for name in ("V", "T_del", "D_tot"):
                self.logger.record(f"rollout/{name}_mean",
                                   float(np.mean([e[name] for e in self.episodes])))  # fmt: skip


class SB3Adapter:
    """An SB3 model in the run lifecycle (:class:`relay_gym.training.lifecycle.TrainerAdapter`):
    its checkpoints are the models ``checkpoints/step_<N>.zip`` themselves."""

    model_suffix = ".zip"

    def __init__(self, settings: RunSettings) -> None:
        from relay_gym.training.lifecycle import run_device

        self.settings = settings
        self.config = training_config(settings)
        self.spg = self.config.n_agents if settings.view == "slot" else 1
        self.meta = model_meta(settings, self.config)
        self.device = run_device(settings)
        self.model: Any = None
        self.env: Any = None

    def state_files(self, run: RunFolder) -> list[tuple[int, Path]]:
        return run.checkpoint_files("step", ".zip")

    def load_state(self, path: Path) -> int:
        self.model = sb3_class(self.settings.algo).load(str(path), device=self.device)
        return self.game_steps()

    def build(self, lifecycle: Any) -> None:
        from stable_baselines3.common.logger import Logger

        s = self.settings
        self.env = _make_env(s, self.config, s.n_games, seed=s.seed + lifecycle.start)
        if self.model is None:
            self.model = build_model(s, self.env, self.device)
        else:
            self.model.set_env(self.env)
        self.model.set_logger(Logger(None, [GameStepOutput(lifecycle, self.spg)]))

    def iteration_steps(self) -> int:
        """Game steps between two updates: a rollout of ``n_steps`` steps of every game
        (on-policy), ``train_freq`` steps (off-policy, counted in steps) or one step."""
        freq = getattr(self.model, "train_freq", None)
        by_step = freq is not None and str(freq.unit.value) == "step"
        per_game = getattr(self.model, "n_steps", None) or (freq.frequency if by_step else 1)
        return int(per_game) * self.settings.n_games

    def warm_start(self, ws: Any, seed: int) -> tuple[int, list[dict[str, float]]]:
        return imitate(self.model, self.env, self.config, self.settings, ws, seed)

    def learn(self, lifecycle: Any) -> None:
        s = self.settings
        remaining = s.steps * self.spg - int(self.model.num_timesteps)
        if remaining > 0:
            callback, fresh = RelayCallback(self, lifecycle), lifecycle.start == 0
            self.model.learn(total_timesteps=remaining, callback=callback,
                             reset_num_timesteps=fresh, progress_bar=False)  # fmt: skip
            callback.boundary()  # the last rollout's end

    def game_steps(self) -> int:
        return int(self.model.num_timesteps // self.spg)

    def save_state(self, run: RunFolder, game_steps: int, extra: dict[str, Any]) -> None:
        self.export(run.checkpoint_path(game_steps, ".zip"), extra)

    def eval_agents(self) -> tuple[list[int], list[int]]:
        return [self.config.n_agents], []

    def policy(self, config: RelayConfig) -> Any:
        from relay_gym.models.sb3 import SB3Policy

        return SB3Policy(self.model, dict(self.meta), config)

    def export(self, path: Path, extra: dict[str, Any]) -> Path:
        return save_model(self.model, self.env, path, extra)

    def status_extra(self) -> dict[str, Any]:
        return {}

    def aid_episodes(self) -> dict[str, Any]:  # the aids' episode windows (the lifecycle's)
        return {"games": self.env.engine.episodes_done()}

    def resume_aid_episodes(self, counts: dict[str, Any]) -> None:  # before learn's first reset
        resume_batch(self.env.engine, counts, "games")


def train(settings: RunSettings, run: RunFolder, options: Any) -> int:
    """relay-train's trainer for ppo, a2c, sac, td3: the run lifecycle
    (:mod:`relay_gym.training.lifecycle`) over an :class:`SB3Adapter`; the exit status."""
    from relay_gym.training.lifecycle import run_lifecycle

    return run_lifecycle(SB3Adapter(settings), settings, run, options)
