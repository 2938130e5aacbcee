"""Gymnasium registration of the relay environments (idempotent: importing twice is harmless).

The scenario IDs (one per :data:`relay_gym.core.scenarios.SCENARIO_RECORDS` record, its
``gym_id``) fix their scenario: their entry points (:func:`scenario_env`,
:func:`scenario_vector_env`) refuse a ``directional``, ``jammer`` or ``config`` that disagrees
with it, since ``gym.make`` would otherwise let a keyword override the ID's own.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import gymnasium as gym

from relay_gym.core.config import RelayConfig
from relay_gym.core.scenarios import SCENARIO_RECORDS, Scenario


def env_ids(records: Sequence[Scenario] = SCENARIO_RECORDS) -> dict[str, dict[str, bool]]:
    """ID -> the kwargs it fixes: ``relay_gym/Relay-v0`` (every game parameter a kwarg), then
    each scenario record's ``gym_id`` with its flags."""
    fixed = {r.gym_id: {"directional": r.directional, "jammer": r.jammer} for r in records}
    return {"relay_gym/Relay-v0": {}, **fixed}


#: ID -> fixed kwargs (:func:`env_ids` of the scenario records).
ENV_IDS: dict[str, dict[str, bool]] = env_ids()


def _scenario_kwargs(env_id: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` with the ID's scenario fixed; ``ValueError`` for a conflicting override."""
    fixed = ENV_IDS[env_id]
    config = kwargs.get("config")
    for name, value in fixed.items():
        given = getattr(config, name) if isinstance(config, RelayConfig) else kwargs.get(name)
        if given is not None and given != value:
            where = "config." if isinstance(config, RelayConfig) else ""
            raise ValueError(
                f"{env_id}: {where}{name}={given!r} conflicts with the ID's scenario ({name}="
                f"{value}); drop it, or use relay_gym/Relay-v0 or the ID of that scenario"
            )
    if isinstance(config, RelayConfig):
        return kwargs
    return {**kwargs, **fixed}


def scenario_env(env_id: str, **kwargs: Any) -> gym.Env:
    """The :class:`~relay_gym.envs.env.RelayEnv` of a registered ID (its scenario fixed)."""
    from relay_gym.envs.env import RelayEnv

    return RelayEnv(**_scenario_kwargs(env_id, kwargs))


def scenario_vector_env(env_id: str, num_envs: int = 1, **kwargs: Any) -> gym.vector.VectorEnv:
    """The :class:`~relay_gym.envs.vector_env.RelayVectorEnv` of a registered ID."""
    from relay_gym.envs.vector_env import RelayVectorEnv

    return RelayVectorEnv(num_envs=num_envs, **_scenario_kwargs(env_id, kwargs))


def register_envs() -> None:
    """Register every ID of :data:`ENV_IDS` that is not registered yet."""
    from relay_gym.envs.env import RelayEnv

    for env_id in ENV_IDS:
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=_bound(scenario_env, env_id, RelayEnv.metadata),
            vector_entry_point=_bound(scenario_vector_env, env_id, None),
            kwargs={},
            disable_env_checker=False,
        )


def _bound(factory: Any, env_id: str, metadata: dict | None) -> functools.partial:
    """``factory`` with its ID bound (picklable), carrying the env class's metadata, which
    ``gym.make`` reads from an entry point."""
    make = functools.partial(factory, env_id)
    if metadata is not None:
        make.metadata = metadata  # type: ignore[attr-defined]
    return make
