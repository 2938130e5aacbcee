"""Training of learned policies for the relay game (SB3; TorchRL/BenchMARL).

Modules:

* :mod:`relay_gym.training.aids`: the training aids of SPEC.md ("Training aids"), framework-free
  layers over the batched engine: the exchange bonus (reward iteration) and the curriculum, both
  driven by a training-progress value in [0, 1]; :class:`~relay_gym.training.aids.AidedEngine`
  applies both to an engine. They never change V or the per-episode metrics.
* :mod:`relay_gym.training.envs`: the SB3 training VecEnvs (slot and game view) over an
  ``AidedEngine``, with ``info["is_success"]`` and the true game's metrics in the episode records.
* :mod:`relay_gym.training.run`: run folders (``config.yaml``, one writer by lock, atomic
  checkpoints, what a folder allows, TensorBoard purge, SIGINT/SIGTERM), for every framework;
  :mod:`relay_gym.training.monitor`: status, best V, cadences, aid scalars and exit codes, which
  both trainers share.
* :mod:`relay_gym.training.settings`: :class:`~relay_gym.training.settings.RunSettings`, the
  frozen, typed run, each field declared once (:mod:`relay_gym.training.setting_values`: its
  value checks and parts); :mod:`relay_gym.training.loader`: the one loader and its layers
  (defaults table, ``--warm-start``, ``--hyperparams`` YAML, options, ``--set``).
* :mod:`relay_gym.training.algorithms`: the algorithm registry (a record per ``--algo``: library
  class, on/off-policy, warm start, action types, typed hyperparameters).
* :mod:`relay_gym.training.frameworks`: the registry of frameworks (checks, trainers) and the
  per-(algorithm, scenario, K) defaults table ``conf/defaults.yaml``.
* :mod:`relay_gym.training.heldout`: the periodic evaluation on held-out states through the
  harness's rollout, paired with the baseline (any framework passes a BatchPolicy).
* :mod:`relay_gym.training.sb3_train`: training with Stable-Baselines3 (PPO, SAC, A2C, TD3);
  :mod:`relay_gym.training.policies`: the ``--critic global`` actor-critic policy.
* :mod:`relay_gym.training.curves`: re-exports :mod:`relay_gym.evaluation.learning_curves`
  (learning curves from run folders' TensorBoard logs, ``relay-eval plot learning-curve``).
* :mod:`relay_gym.training.zoo_hyperparams`: rl-zoo3's ``--conf-file`` module for the relay IDs.
* :mod:`relay_gym.training.benchmarl_task`: the relay game as a BenchMARL task (four scenarios,
  any K, YAML configs in ``conf/task/relay``) over
  :class:`relay_gym.envs.torchrl_env.RelayTorchEnv`;
  :mod:`relay_gym.training.benchmarl_hydra`: its Hydra route.
* :mod:`relay_gym.training.marl`: training with BenchMARL (MAPPO, MADDPG, IPPO, MASAC) for
  ``relay-train``; actors exported for the harness (:mod:`relay_gym.evaluation.torch_models`).
* :mod:`relay_gym.training.cli`: the ``relay-train`` console script: settings, checks, the
  folder's lock and config.yaml, then the framework's trainer (docs/training.md);
  :mod:`relay_gym.training.cli_parser`: its command line.

Steps are counted in *game steps* (one step of one game, all K drones; BenchMARL's frames)
whatever the view, so runs of different views and frameworks compare.
"""
