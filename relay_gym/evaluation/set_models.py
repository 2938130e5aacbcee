"""Moved to :mod:`relay_gym.models.networks` and :mod:`relay_gym.models.set_model` (this name
stays for the trainers' imports and the documented entry point ``...set_models:from_env``)."""

from relay_gym.models.networks import SetActor, SetArch, SetCritic, SetEncoder, observe  # noqa: F401
from relay_gym.models.set_model import (  # noqa: F401
    SetModelPolicy,
    from_env,
    load_set_actor,
    load_set_policy,
    save_set_model,
)
