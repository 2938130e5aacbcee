"""rl-zoo3 hyperparameters for the centralized relay IDs (``--conf-file`` module).

Usage (PPO; the module's ``hyperparams`` maps each registered ID to rl-zoo3's settings)::

    python -m rl_zoo3.train --algo ppo --env relay_gym/RelayIso-v0 --gym-packages relay_gym \\
        --conf-file relay_gym.training.zoo_hyperparams -f logs/ --seed 0
    relay-eval --policy logs/ppo/relay_gym-RelayIso-v0_1 --agents 3 --scenario iso

The env is the centralized :class:`relay_gym.envs.env.RelayEnv` (global state in, joint action
out: the ``game`` view of relay-train) with K = 3, training horizon C_time = 1.0 and discrete
actions; ``normalize: true`` wraps it in ``VecNormalize`` (observations and rewards), whose
statistics rl-zoo3 saves beside the model and ``relay-eval`` applies to the observations when it
plays the folder (:mod:`relay_gym.evaluation.zoo_models`). The episode info carries
``is_success``, so rl-zoo3 logs a success rate. Override with rl-zoo3's ``--hyperparams`` and
``--env-kwargs`` (e.g. ``--env-kwargs n_agents:5``). These are a starting point, not tuned.
"""

from __future__ import annotations

from typing import Any

from relay_gym.core.scenarios import SCENARIO_RECORDS

_ENV_KWARGS = {"n_agents": 3, "horizon_factor": 1.0, "action_type": "discrete"}

_PPO: dict[str, Any] = {
    "policy": "MlpPolicy",
    "n_timesteps": 1_000_000,
    "n_envs": 16,
    "n_steps": 256,
    "batch_size": 512,
    "n_epochs": 5,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "learning_rate": 3e-4,
    "ent_coef": 0.005,
    "normalize": "{'norm_obs': True, 'norm_reward': False}",
    "env_kwargs": _ENV_KWARGS,
}

#: rl-zoo3 reads ``hyperparams[env_id]`` (then ``hyperparams["default"]``).
hyperparams: dict[str, dict[str, Any]] = {
    env_id: {**_PPO, "env_kwargs": dict(_ENV_KWARGS)}
    for env_id in (s.gym_id for s in SCENARIO_RECORDS)
}
hyperparams["default"] = {**_PPO, "env_kwargs": dict(_ENV_KWARGS)}
