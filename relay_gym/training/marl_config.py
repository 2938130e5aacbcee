"""The BenchMARL side of relay-train's settings: the ``Experiment``'s task, algorithm, model and
experiment configs of a run, each ``hyperparams`` value checked against the field's declared type
(a string for a float field is refused; ``1e-4`` is a float) before the run folder is touched
(:func:`check`)."""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from relay_gym.training.algorithms import algorithm_record, algorithm_records
from relay_gym.training.entropy_schedule import EntropyDecay
from relay_gym.training.settings import RunSettings

#: ExperimentConfig fields relay-train sets from the settings (not overridable).
FORCED_EXPERIMENT = ("loggers", "create_json", "evaluation", "render", "save_folder",
                     "max_n_frames", "max_n_iters", "checkpoint_interval", "checkpoint_at_end",
                     "keep_checkpoints_num", "evaluation_episodes", "prefer_continuous_actions",
                     "on_policy_collected_frames_per_batch",
                     "off_policy_collected_frames_per_batch", "on_policy_n_envs_per_worker",
                     "off_policy_n_envs_per_worker", "exclude_buffer_from_checkpoint",
                     "sampling_device", "train_device", "buffer_device",
                     "restore_file")  # fmt: skip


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


def ppo_loss_algorithms() -> list[str]:
    """The BenchMARL algorithms of the registry with a PPO loss (the on-policy ones): an
    entropy coefficient to schedule and a Gaussian actor to warm-start."""
    return [r.name for r in algorithm_records() if r.framework == "benchmarl" and r.on_policy]


def entropy_schedule(algo: str, overrides: Any) -> EntropyDecay | None:
    """The per-batch entropy decay named in ``hyperparams.algorithm`` (None: constant);
    ``ValueError`` for a bad one or for an algorithm without an entropy coefficient."""
    options = dict(overrides or {})
    schedule = EntropyDecay.from_algorithm(options)
    if schedule is None and "entropy_floor" in options:
        raise ValueError("hyperparams.algorithm.entropy_floor: only with entropy_decay")
    if schedule is not None and algo not in ppo_loss_algorithms():
        raise ValueError(
            f"hyperparams.algorithm.entropy_decay: {algo} has no entropy coefficient to decay "
            f"(only {', '.join(ppo_loss_algorithms())})"
        )
    return schedule


def _algorithm_config(algo: str, overrides: Any) -> Any:
    cls = algorithm_record(algo).library_class_object()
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


def experiment_config(settings: RunSettings, run_dir: Path, device: str = "cpu") -> Any:
    """BenchMARL's ExperimentConfig for a run's settings (frames, batch, checkpoints, folder;
    ``hyperparams.experiment`` for the rest, ``gamma`` included)."""
    from benchmarl.experiment import ExperimentConfig

    batch = frames_per_batch(settings)
    forced = {
        "loggers": [], "create_json": False, "evaluation": False, "render": False,
        "save_folder": str(run_dir), "max_n_frames": settings.steps, "max_n_iters": None,
        "checkpoint_interval": 0, "checkpoint_at_end": True, "keep_checkpoints_num": 2,
        "evaluation_episodes": 1,
        "prefer_continuous_actions": settings.action_type == "continuous",
        "on_policy_collected_frames_per_batch": batch,
        "off_policy_collected_frames_per_batch": batch,
        "on_policy_n_envs_per_worker": settings.n_games,
        "off_policy_n_envs_per_worker": settings.n_games,
        "exclude_buffer_from_checkpoint": True,
        "sampling_device": device, "train_device": device, "buffer_device": device,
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


def experiment_parts(settings: RunSettings, run_dir: Path, device: str = "cpu") -> dict[str, Any]:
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
        "config": experiment_config(settings, run_dir, device),
    }


def check(settings: RunSettings) -> None:
    """``ValueError`` for settings a BenchMARL run cannot take (the configs are built, so bad
    names and types fail here, before the run folder is touched). The registry's checks (the
    record's action types and warm start, the ``hyperparams`` keys) ran before
    (:func:`relay_gym.training.frameworks.check_settings`)."""
    algo = settings.algo
    if algorithm_record(algo).framework != "benchmarl":
        raise ValueError(f"--algo {algo!r}: not a BenchMARL algorithm")
    if settings.observation not in ("local", "maddpg"):
        raise ValueError(
            f"observation: got {settings.observation!r}; the TorchRL agents observe 'local' "
            "or 'maddpg' (the global state is the critics' separate input)"
        )
    if settings.view != "slot" or settings.critic != "local":
        raise ValueError(
            f"--view / --critic are SB3 options; {algo} has its own critic "
            "(centralized for mappo, maddpg, masac; local for ippo)"
        )
    if settings.warm_start is not None and settings.action_type != "continuous":
        raise ValueError(
            f"warm_start: {algo} with {settings.action_type} actions cannot take it (its "
            "Gaussian actor is fitted): give --action-type continuous, or drop --warm-start"
        )
    hp = settings.hyperparams
    _algorithm_config(algo, hp.get("algorithm") or {})
    _model_config(hp.get("model") or {})
    experiment_config(settings, Path("."))
    from relay_gym.training.benchmarl_task import task_game

    task = make_task(settings)
    task_game(task.name, dict(task.config))
