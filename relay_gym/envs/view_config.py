"""Game parameters of the multi-agent views: a RelayConfig, or its fields as keyword arguments."""

from __future__ import annotations

from typing import Any

from relay_gym.baseline.derived_budget import resolve_budget
from relay_gym.core.config import RelayConfig, config_field_names
from relay_gym.core.engine import METRIC_NAMES, METRIC_TYPES


def config_from_kwargs(
    config: RelayConfig | None, game_kwargs: dict[str, Any], where: str
) -> RelayConfig:
    """The game's config: ``config`` itself, or a RelayConfig built from ``game_kwargs``.

    ``game_kwargs`` may hold only RelayConfig fields (``n_agents``, ``directional``, ...), and not
    together with ``config``; anything else is a ``ValueError`` naming ``where`` and the keys.
    This is the convention of every view (``RelayEnv``, ``RelayVectorEnv``, ``parallel_env``,
    ``slot_vec_env``, ``game_vec_env``, the TorchRL env). ``budget="derived"`` is resolved into its
    coefficients here, when the view is built (:func:`relay_gym.baseline.resolve_budget`).
    """

    allowed = config_field_names()
    unknown = sorted(set(game_kwargs) - set(allowed))
    if unknown:
        raise ValueError(
            f"{where}: unknown keyword arguments {unknown}; game parameters are {list(allowed)}"
        )
    if config is not None:
        if not isinstance(config, RelayConfig):
            raise ValueError(f"{where}.config: got {type(config).__name__}; expected RelayConfig")
        if game_kwargs:
            raise ValueError(
                f"{where}: got config and game parameters {sorted(game_kwargs)}; give one of them"
            )
        return resolve_budget(config)
    return resolve_budget(RelayConfig(**game_kwargs))


def agent_names(n_agents: int) -> list[str]:
    """The agent IDs ``drone_0 .. drone_{K-1}``."""
    return [f"drone_{k}" for k in range(n_agents)]


def metrics_as_python(metrics: dict[str, Any], j: int) -> dict[str, float | int | bool]:
    """Entry ``j`` of the engine's batched episode metrics as plain Python scalars."""
    return {name: METRIC_TYPES[name](metrics[name][j]) for name in METRIC_NAMES}
