"""Gymnasium registration of the relay environments (idempotent: importing twice is harmless)."""

from __future__ import annotations

import gymnasium as gym

#: ID -> fixed kwargs. ``Relay-v0`` takes every game parameter as a kwarg.
ENV_IDS: dict[str, dict[str, bool]] = {
    "relay_gym/Relay-v0": {},
    "relay_gym/RelayIso-v0": {"directional": False, "jammer": False},
    "relay_gym/RelayIsoJam-v0": {"directional": False, "jammer": True},
    "relay_gym/RelayDir-v0": {"directional": True, "jammer": False},
    "relay_gym/RelayDirJam-v0": {"directional": True, "jammer": True},
}

def register_envs() -> None:
    """Register every ID of :data:`ENV_IDS` that is not registered yet."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="relay_gym.envs.env:RelayEnv",
            vector_entry_point="relay_gym.envs.vector_env:RelayVectorEnv",
            kwargs=dict(kwargs),
            disable_env_checker=False,
        )
