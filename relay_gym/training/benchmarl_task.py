"""The relay game as a BenchMARL task (needs the ``benchmarl`` extra).

One task per scenario record (:data:`relay_gym.core.scenarios.SCENARIO_RECORDS`): ``RelayTask.ISO``,
``ISO_JAM``, ``DIR``, ``DIR_JAM`` (BenchMARL names ``relay/iso``, ``relay/iso_jam``, ...), the
enum built from the records. Their YAML configs ship in this package
(``relay_gym/training/conf/task/relay/*.yaml``, written from the records by
:func:`task_config_text`, ``python -m relay_gym.training.benchmarl_task --write-configs``) with
the fields ``scenario`` (fixed by the task), ``n_agents`` (any K >= 1), ``horizon_factor`` (C_time
of T_max; training: 1.0), ``observation`` ("local", the paper's MAPPO view, or "maddpg") and
``aids`` (``{"bonus": ..., "curriculum": ...}``, :class:`relay_gym.training.aids.TrainingAids`).

Each builds a :class:`relay_gym.envs.torchrl_env.RelayTorchEnv` of BenchMARL's ``num_envs``
games, with discrete or continuous actions as the algorithm prefers, the group ``"agents"`` (the
K drones), the global state as BenchMARL's ``state`` (centralized critics), and
:meth:`RelayTaskClass.log_info` adds the true game's episode metrics of the collected batch to
BenchMARL's logs (``collection/relay/success_rate``, ``.../V_mean``, ``.../T_del_mean``,
``.../D_tot_mean``). The Python route (``RelayTask.ISO.get_from_yaml()``, then BenchMARL's
``Experiment``) is on docs/views/torchrl.md. Importing this module also registers the tasks in
BenchMARL's ``task_config_registry``, which the Hydra route
(:mod:`relay_gym.training.benchmarl_hydra`) needs.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import torch
from benchmarl.environments import Task, TaskClass, task_config_registry
from benchmarl.utils import _read_yaml_config
from tensordict import TensorDictBase
from torchrl.data import Composite
from torchrl.envs import EnvBase

from relay_gym.core.config import RelayConfig
from relay_gym.core.scenarios import SCENARIO_NAMES, SCENARIO_RECORDS, Scenario
from relay_gym.envs.torchrl_env import GROUP, RelayTorchEnv, episode_metrics_of
from relay_gym.training.aids import AidedEngine, TrainingAids

#: BenchMARL's environment name of the relay tasks.
ENV_NAME = "relay"
#: Folder of the shipped YAML task configs.
TASK_CONF = Path(__file__).parent / "conf" / "task" / ENV_NAME
#: Task config keys and their defaults (besides ``scenario``, which the task fixes).
TASK_DEFAULTS: dict[str, Any] = {
    "n_agents": 3,
    "horizon_factor": 1.0,
    "observation": "local",
    "aids": {"bonus": None, "curriculum": None},
}
#: The metrics log_info reports, with the names they get there.
LOGGED = {"success": "success_rate", "V": "V_mean", "T_del": "T_del_mean", "D_tot": "D_tot_mean"}


def task_scenario(task_name: str) -> str:
    """The scenario of a task name: ``"ISO_JAM"`` / ``"iso_jam"`` -> ``"iso-jam"``."""
    for record in SCENARIO_RECORDS:
        if task_name in (record.task_name, record.enum_name):
            return record.name
    raise ValueError(f"relay task: got {task_name!r}; allowed: {', '.join(SCENARIO_NAMES)}")


def task_game(task_name: str, config: dict[str, Any]) -> tuple[RelayConfig, str, TrainingAids]:
    """(game config, observation kind, aids) of a relay task config; ``ValueError`` for a bad
    or unknown key, or a scenario that is not the task's."""
    scenario = task_scenario(task_name)
    unknown = sorted(set(config) - set(TASK_DEFAULTS) - {"scenario"})
    if unknown:
        allowed = ", ".join(["scenario", *TASK_DEFAULTS])
        raise ValueError(f"relay task config: unknown keys {unknown}; allowed: {allowed}")
    if config.get("scenario", scenario) != scenario:
        raise ValueError(
            f"relay task {task_name.lower()}: config scenario {config['scenario']!r} is not the "
            f"task's {scenario!r}"
        )
    full = {**TASK_DEFAULTS, **config}
    game = RelayConfig.for_scenario(
        scenario, n_agents=int(full["n_agents"]), horizon_factor=float(full["horizon_factor"])
    )
    aids = TrainingAids.from_dict(full["aids"])
    return game, str(full["observation"]), aids


def aided_engine_factory(aids: TrainingAids) -> Any:
    """The ``engine_factory`` of a RelayTorchEnv with ``aids`` (None when no aid is on): the SB3
    path's :class:`relay_gym.training.aids.AidedEngine`."""
    if not aids.any:
        return None

    def factory(config: RelayConfig, n_games: int, seed: int | None) -> AidedEngine:
        return AidedEngine(config, n_games, aids, seed=seed)

    return factory


class RelayTaskClass(TaskClass):
    """A relay task with its config (module docstring)."""

    def get_env_fun(
        self,
        num_envs: int,
        continuous_actions: bool,
        seed: int | None,
        device: Any,
    ) -> Callable[[], EnvBase]:
        game, observation, aids = task_game(self.name, dict(self.config))
        action_type = "continuous" if continuous_actions else "discrete"

        def make() -> EnvBase:
            env = RelayTorchEnv(
                num_envs,
                config=game,
                observation=observation,
                action_type=action_type,
                seed=seed,
                engine_factory=aided_engine_factory(aids),
                device=device,
            )
            self._made().add(env)
            return env

        return make

    def _made(self) -> weakref.WeakSet:
        made = self.__dict__.get("_envs")
        if made is None:
            made = self.__dict__["_envs"] = weakref.WeakSet()
        return made

    def envs(self) -> list[RelayTorchEnv]:
        """The envs this task has built that are still alive (the trainer sets their
        ``progress``)."""
        return list(self._made())

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("_envs", None)  # BenchMARL pickles the task; the envs stay out
        return state

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return True

    def has_render(self, env: EnvBase) -> bool:
        return False

    def max_steps(self, env: EnvBase) -> int:
        return int(_base(env).config.max_steps)

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return {GROUP: list(_base(env).agent_names)}

    def observation_spec(self, env: EnvBase) -> Composite:
        spec = env.full_observation_spec_unbatched.clone()
        for key in list(spec.keys()):
            if key != GROUP:
                del spec[key]
        return spec

    def info_spec(self, env: EnvBase) -> Composite | None:
        return None

    def state_spec(self, env: EnvBase) -> Composite | None:
        return Composite({"state": env.full_observation_spec_unbatched["state"].clone()})

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec_unbatched

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        return None

    @staticmethod
    def env_name() -> str:
        return ENV_NAME

    @staticmethod
    def log_info(batch: TensorDictBase) -> dict[str, float]:
        """Means of the true game's metrics over the episodes that end in ``batch``."""
        if ("next", "episode", "V") not in batch.keys(True, True):
            return {}
        metrics = episode_metrics_of(batch)
        if metrics["V"].numel() == 0:
            return {}
        return {
            f"collection/{ENV_NAME}/{label}": metrics[name].to(torch.float).mean().item()
            for name, label in LOGGED.items()
        }


def _base(env: EnvBase) -> RelayTorchEnv:
    """The RelayTorchEnv under TorchRL's transforms."""
    base = getattr(env, "base_env", env)
    while not isinstance(base, RelayTorchEnv) and hasattr(base, "base_env"):
        base = base.base_env
    if not isinstance(base, RelayTorchEnv):
        raise TypeError(f"relay task: expected a RelayTorchEnv, got {type(base).__name__}")
    return base


class _RelayTaskBase(Task):
    """The methods of :data:`RelayTask` (an enum without members can be extended)."""

    @staticmethod
    def associated_class() -> type[TaskClass]:
        return RelayTaskClass

    def get_from_yaml(self, path: str | None = None) -> TaskClass:
        """The task with the config shipped in this package (or the YAML file at ``path``)."""
        yaml_path = Path(path) if path is not None else TASK_CONF / f"{self.name.lower()}.yaml"
        config = _read_yaml_config(str(yaml_path))
        config.pop("defaults", None)
        task_game(self.name, config)  # validate
        return self.get_task(config=config)


def task_enum(records: Sequence[Scenario] = SCENARIO_RECORDS) -> type[Task]:
    """The BenchMARL task enum of ``records``: one member per scenario (``ISO_JAM``)."""
    return _RelayTaskBase(  # type: ignore[call-arg]
        "RelayTask",
        [(record.enum_name, None) for record in records],
        module=__name__,
        qualname="RelayTask",
    )


#: The relay tasks, one member per scenario record (``RelayTask.ISO_JAM``; module docstring).
RelayTask = task_enum()


def task_config_text(scenario: str) -> str:
    """The shipped YAML task config of ``scenario`` (``conf/task/relay/<task>.yaml``)."""
    task = scenario.replace("-", "_")
    return (
        f'# BenchMARL task relay/{task}: the relay game, scenario "{scenario}" '
        "(relay_gym.training.benchmarl_task).\n"
        f"scenario: {scenario}\n"
        "# K, the number of drones (any K >= 1).\n"
        "n_agents: 3\n"
        "# C_time of T_max: the game trains at 1.0 (evaluation uses 1.5).\n"
        "horizon_factor: 1.0\n"
        '# The drones\' observation: "local" (the paper\'s MAPPO view) or "maddpg" (the paper\'s '
        "MADDPG view).\n"
        "observation: local\n"
        "# Training aids (relay_gym.training.aids): {bonus: {...} | true | null, curriculum: ... | "
        "null}.\n"
        "aids:\n  bonus: null\n  curriculum: null\n"
    )


def write_task_configs(folder: Path = TASK_CONF) -> list[Path]:
    """Write the YAML task config of every scenario record into ``folder``; the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for record in SCENARIO_RECORDS:
        path = folder / f"{record.task_name}.yaml"
        path.write_text(task_config_text(record.name))
        paths.append(path)
    return paths


def register_tasks() -> None:
    """Make ``relay/<task>`` known to BenchMARL's loaders (idempotent)."""
    for task in RelayTask:
        task_config_registry[f"{ENV_NAME}/{task.name.lower()}"] = task


register_tasks()


if __name__ == "__main__":
    import sys

    if sys.argv[1:] != ["--write-configs"]:
        sys.exit("usage: python -m relay_gym.training.benchmarl_task --write-configs")
    for written in write_task_configs():
        print(written)
