"""The game core: SPEC.md's rules as one batched numpy engine.

Modules: :mod:`~relay_gym.core.config` (``RelayConfig``), :mod:`~relay_gym.core.comms` (gain, SINR,
link test), :mod:`~relay_gym.core.engine` (``RelayEngine``, arrays ``(n_envs, K, ...)``),
:mod:`~relay_gym.core.initial_states`, :mod:`~relay_gym.core.budget`,
:mod:`~relay_gym.core.actions`, :mod:`~relay_gym.core.observations`, and the batched policy
protocol with its play loop (:mod:`~relay_gym.core.policy`, :mod:`~relay_gym.core.rollout`).
Nothing here imports the environment adapters, the baseline, the harness or the training code.
"""
