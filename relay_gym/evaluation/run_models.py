"""Moved to :mod:`relay_gym.models.run_folder` (this name stays for the trainers' imports)."""

from relay_gym.models.run_folder import RUN_MODEL_STEMS, checkpoint_name  # noqa: F401
