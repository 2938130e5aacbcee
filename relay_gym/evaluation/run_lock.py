"""Moved to :mod:`relay_gym.models.folder_lock` (this name stays for the trainers' imports)."""

from relay_gym.models.folder_lock import FolderLock  # noqa: F401
