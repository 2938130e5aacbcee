"""The Hydra route of the BenchMARL task: BenchMARL's own ``run.py``, with the relay tasks.

    python -m relay_gym.training.benchmarl_hydra algorithm=mappo task=relay/iso \\
        task.n_agents=5 experiment.max_n_frames=200000 "experiment.loggers=[csv]"

``algorithm``, ``experiment`` and ``model`` are BenchMARL's own config groups (found through the
``pkg://benchmarl.conf`` search path of ``relay_gym/training/conf/config.yaml``); ``task`` is one of
``relay/iso``, ``relay/iso_jam``, ``relay/dir``, ``relay/dir_jam`` (shipped in
``relay_gym/training/conf/task/relay``), with ``task.n_agents``, ``task.observation``,
``task.horizon_factor`` and ``task.aids`` as overrides. Outputs go where Hydra puts them
(``outputs/<date>/<time>/``), as with BenchMARL. Use ``relay-train`` for run folders that
``relay-eval`` plays; this route is BenchMARL's experiment as it is.
"""

from __future__ import annotations

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

import relay_gym.training.benchmarl_task  # noqa: F401  (registers relay/<task> with BenchMARL)


@hydra.main(version_base=None, config_path="conf", config_name="config")
def hydra_experiment(cfg: DictConfig) -> None:
    """Build the BenchMARL experiment of ``cfg`` and run it."""
    from benchmarl.hydra_config import load_experiment_from_hydra

    choices = HydraConfig.get().runtime.choices
    print(f"\nAlgorithm: {choices.algorithm}, Task: {choices.task}\n")
    print(OmegaConf.to_yaml(cfg))
    load_experiment_from_hydra(cfg, task_name=choices.task).run()


if __name__ == "__main__":
    hydra_experiment()
