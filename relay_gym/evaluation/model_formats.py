"""Moved to :mod:`relay_gym.models.formats` (this name stays for the trainers' imports)."""

from relay_gym.models.formats import FORMATS, find_model, run_folder_model  # noqa: F401
