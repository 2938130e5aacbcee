"""relay-gym: the relay game of Persson et al., a batched MARL scaling benchmark.

Importing the package registers the Gymnasium IDs (see :mod:`relay_gym.envs.registration`).
The multi-agent views load lazily, so the core needs neither PettingZoo nor SB3:
``relay_gym.parallel_env(...)`` (PettingZoo), ``relay_gym.slot_vec_env(...)`` and
``relay_gym.game_vec_env(...)`` (Stable-Baselines3), ``relay_gym.RelayTorchEnv(...)`` (TorchRL).
"""

from __future__ import annotations

from typing import Any

from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine, StepResult
from relay_gym.core.initial_states import InitialStates, dimensioning_states, sample_initial_states
from relay_gym.envs.registration import register_envs

register_envs()

_LAZY = {
    "parallel_env": "relay_gym.envs.pettingzoo_env",
    "RelayParallelEnv": "relay_gym.envs.pettingzoo_env",
    "slot_vec_env": "relay_gym.envs.sb3_vec_env",
    "game_vec_env": "relay_gym.envs.sb3_vec_env",
    "RelaySlotVecEnv": "relay_gym.envs.sb3_vec_env",
    "RelayGameVecEnv": "relay_gym.envs.sb3_vec_env",
    "RelayEnv": "relay_gym.envs.env",
    "RelayVectorEnv": "relay_gym.envs.vector_env",
    "RelayTorchEnv": "relay_gym.envs.torchrl_env",
    "BaselinePolicy": "relay_gym.baseline",
}


def __getattr__(name: str) -> Any:
    """Load the views that need optional dependencies only when they are used."""
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'relay_gym' has no attribute {name!r}")


__all__ = [
    "SCENARIOS",
    "BaselinePolicy",
    "InitialStates",
    "RelayConfig",
    "RelayEngine",
    "RelayEnv",
    "RelayGameVecEnv",
    "RelayParallelEnv",
    "RelaySlotVecEnv",
    "RelayTorchEnv",
    "RelayVectorEnv",
    "StepResult",
    "dimensioning_states",
    "game_vec_env",
    "parallel_env",
    "register_envs",
    "sample_initial_states",
    "slot_vec_env",
]
__version__ = "0.1.0"
