"""relay-gym: the relay game of Persson et al., a batched MARL scaling benchmark.

Importing the package registers the Gymnasium IDs (see :mod:`relay_gym.registration`).
"""

from relay_gym.config import SCENARIOS, RelayConfig
from relay_gym.engine import RelayEngine, StepResult
from relay_gym.initial_states import InitialStates, dimensioning_states, sample_initial_states
from relay_gym.registration import register_envs

register_envs()

__all__ = [
    "SCENARIOS",
    "InitialStates",
    "RelayConfig",
    "RelayEngine",
    "StepResult",
    "dimensioning_states",
    "register_envs",
    "sample_initial_states",
]
__version__ = "0.1.0"
