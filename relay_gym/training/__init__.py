"""Training of learned policies for the relay game (SB3; TorchRL/BenchMARL).

Modules:

* :mod:`relay_gym.training.aids`: the training aids of SPEC.md ("Training aids"), framework-free
  layers over the batched engine: the exchange bonus (reward iteration) and the curriculum, both
  driven by a training-progress value in [0, 1]; :class:`~relay_gym.training.aids.AidedEngine`
  applies both to an engine. They never change V or the per-episode metrics.
* :mod:`relay_gym.training.envs`: the SB3 training VecEnvs (slot and game view) over an
  ``AidedEngine``, with ``info["is_success"]`` and the true game's metrics in the episode records.
* :mod:`relay_gym.training.lifecycle`: the one run lifecycle of every framework (resume, warm
  start and its step-0 evaluation, evaluation and checkpoint cadences, best and final model,
  one TensorBoard writer in game steps, status); each framework is an adapter of it.
  :mod:`relay_gym.training.warm_start`: the one warm-start stage (expert play, demonstrations,
  fit loop, seed rule). :mod:`relay_gym.training.run`: run folders (``config.yaml``, one writer
  by lock, atomic checkpoints, what a folder allows, TensorBoard purge);
  :mod:`relay_gym.training.signals`: SIGINT / SIGTERM / SIGHUP; :mod:`relay_gym.training.monitor`:
  status, best V, cadences, aid scalars and exit codes.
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
* :mod:`relay_gym.training.sb3_train`: training with Stable-Baselines3 (PPO, SAC, A2C, TD3; its
  settings in :mod:`relay_gym.training.sb3_config`);
  :mod:`relay_gym.training.policies`: the ``--critic global`` actor-critic policy.
* :mod:`relay_gym.training.zoo_hyperparams`: rl-zoo3's ``--conf-file`` module for the relay IDs.
* :mod:`relay_gym.training.benchmarl_task`: the relay game as a BenchMARL task (four scenarios,
  any K, YAML configs in ``conf/task/relay``) over
  :class:`relay_gym.envs.torchrl_env.RelayTorchEnv`;
  :mod:`relay_gym.training.benchmarl_hydra`: its Hydra route.
* :mod:`relay_gym.training.marl`: training with BenchMARL (MAPPO, MADDPG, IPPO, MASAC) for
  ``relay-train`` (its configs in :mod:`relay_gym.training.marl_config`); actors exported for
  the harness (:mod:`relay_gym.models.torch_actor`).
* :mod:`relay_gym.training.set_train`: ``--algo set-mappo``, one team-size-invariant policy
  trained in stages cycling K, with the PPO update of :mod:`relay_gym.training.set_ppo`.
* :mod:`relay_gym.training.cli`: the ``relay-train`` console script: settings, checks, the
  folder's lock and config.yaml, then the framework's trainer (docs/training.md);
  :mod:`relay_gym.training.cli_parser`: its command line.

Steps are counted in *game steps* (one step of one game, all K drones; BenchMARL's frames)
whatever the view and framework, in logs, TensorBoard and status, so runs compare.
"""
