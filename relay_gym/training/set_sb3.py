"""Moved to :mod:`relay_gym.models.networks` (kept: saved SB3 models name this class path)."""

from relay_gym.models.networks import SetFeaturesExtractor, nearest_entities, set_policy_kwargs  # noqa: F401
