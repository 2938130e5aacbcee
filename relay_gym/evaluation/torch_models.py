"""Moved to :mod:`relay_gym.models.torch_actor` (this name stays for the trainers' imports)."""

from relay_gym.models.torch_actor import (  # noqa: F401
    TorchActorPolicy,
    load_torch_policy,
    read_metadata,
    save_torch_actor,
)
