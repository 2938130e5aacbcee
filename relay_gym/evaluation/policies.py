"""Policies by name: the registry the evaluation harness builds its policies from.

A factory takes the game's config and an integer seed (used by stochastic policies only) and
returns a :class:`~relay_gym.core.policy.BatchPolicy`. Factories are looked up by name inside the
worker processes, so a run only ever passes names and seeds between processes. New kinds of
policy (model files, ``module:callable`` entry points) plug in by registering a factory or by
extending :func:`make_policy`'s name resolution.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

from relay_gym.core.config import RelayConfig
from relay_gym.core.policy import BatchPolicy, PassivePolicy, RandomPolicy

#: (config, seed) -> policy.
PolicyFactory = Callable[[RelayConfig, int], BatchPolicy]


@dataclass(frozen=True)
class PolicyEntry:
    """A registered policy: its factory and a one-line description for ``--help``."""

    factory: PolicyFactory
    description: str


_REGISTRY: dict[str, PolicyEntry] = {}


def register_policy(name: str, factory: PolicyFactory, description: str) -> None:
    """Make ``name`` a policy of the harness (replaces an earlier entry of that name)."""
    _REGISTRY[name] = PolicyEntry(factory, description)


def policy_names() -> list[str]:
    """Names of the registered policies, in registration order."""
    return list(_REGISTRY)


def policy_descriptions() -> dict[str, str]:
    """name -> one-line description."""
    return {name: entry.description for name, entry in _REGISTRY.items()}


def make_policy(name: str, config: RelayConfig, seed: int = 0) -> BatchPolicy:
    """The policy called ``name`` for ``config``'s game; ``seed`` drives stochastic policies.

    Raises ``ValueError`` for an unknown name (listing the known ones) and for a policy whose
    package cannot be imported.
    """
    if name not in _REGISTRY:
        raise ValueError(f"policy: got {name!r}; allowed: {', '.join(policy_names())}")
    return _REGISTRY[name].factory(config, seed)


def _from_class(spec: str) -> PolicyFactory:
    """A factory calling the class ``module:Class`` named by ``spec`` with the game's config,
    imported when the policy is first made (so the registry imports no policy package)."""

    module, name = spec.split(":")

    def factory(config: RelayConfig, seed: int) -> BatchPolicy:
        try:
            cls = getattr(importlib.import_module(module), name)
        except ImportError as exc:
            raise ValueError(f"policy: {module}.{name} cannot be imported ({exc})") from None
        return cls(config)

    return factory


register_policy("baseline", _from_class("relay_gym.baseline:BaselinePolicy"),
                "the paper's planner + executor (relay_gym.baseline)")  # fmt: skip
register_policy(
    "planner",
    _from_class("relay_gym.planner:PlannerPolicy"),
    "the best of scored baseline variants per state, never below the baseline (relay_gym.planner)",
)
register_policy("passive", lambda config, seed: PassivePolicy(), "no drone moves or turns")
register_policy(
    "random", lambda config, seed: RandomPolicy(seed), "uniform continuous actions in [-1, 1]"
)
