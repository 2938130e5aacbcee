"""Moved to :mod:`relay_gym.models.sb3` (this name stays for the trainers' imports)."""

from relay_gym.models.sb3 import (  # noqa: F401
    RecurrentSB3Policy,
    SB3Policy,
    load_sb3_policy,
    meta_path,
    model_path,
    read_metadata,
    save_sb3_model,
)
