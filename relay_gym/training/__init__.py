"""Training of learned policies for the relay game (SB3; TorchRL/BenchMARL).

One run lifecycle (:mod:`relay_gym.training.lifecycle`: resume, warm start, evaluation and
checkpoint cadences, best and final model, TensorBoard, status) serves every framework, each an
adapter of it: Stable-Baselines3 (:mod:`relay_gym.training.sb3_train`), BenchMARL
(:mod:`relay_gym.training.marl`) and the team-size-invariant ``set-mappo``
(:mod:`relay_gym.training.set_train`). A run is a frozen
:class:`~relay_gym.training.settings.RunSettings` read by the one loader
(:mod:`relay_gym.training.loader`); the algorithms and frameworks are registries
(:mod:`relay_gym.training.algorithms`, :mod:`relay_gym.training.frameworks`); the training aids
(:mod:`relay_gym.training.aids`) never change V or the per-episode metrics; ``relay-train`` is
:mod:`relay_gym.training.cli`. docs/layout.md lists every module.

Steps are counted in *game steps* (one step of one game, all K drones; BenchMARL's frames)
whatever the view and framework, in logs, TensorBoard and status, so runs compare.
"""
