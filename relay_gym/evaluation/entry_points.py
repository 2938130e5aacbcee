"""Policies from Python entry points: ``--policy pkg.mod:make_policy``.

An entry point names a callable as ``module:attribute`` (the attribute may be dotted, e.g.
``pkg.mod:Factory.build``). The callable takes the game's
:class:`~relay_gym.core.config.RelayConfig`
and returns a :class:`~relay_gym.core.policy.BatchPolicy`; if it also accepts a keyword ``seed``
(or ``**kwargs``), the harness passes the policy seed too, so stochastic policies stay seeded.
This is how policies that are not SB3 model files (the later MAPPO and MADDPG ones) plug in.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from relay_gym.core.config import ACTION_TYPES, RelayConfig
from relay_gym.core.policy import BatchPolicy
from relay_gym.models.formats import MODEL_KINDS, find_model

_SPEC = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


#: What a ``--policy`` name can denote (see :func:`policy_kind`): a model of each format of
#: :data:`relay_gym.models.formats.FORMATS`, an entry point, a registered name.
POLICY_KINDS = (*MODEL_KINDS, "entry point", "registered")


def policy_kind(name: str) -> str:
    """Which kind of policy a ``--policy`` name denotes (the one place that tells them apart):
    a model of a format of :data:`relay_gym.models.formats.FORMATS` (its name, e.g. ``"torch
    model"`` for a ``.pt`` file, ``"sb3 model"`` for a ``.zip`` file or an rl-zoo3 run folder; a
    relay-train run folder is the kind of the model it is played by), ``"entry point"``
    (containing ``:``) or ``"registered"`` (a name of the harness's registry)."""
    found = find_model(name, announce=False)
    if found is not None:
        return found.format.name
    if ":" in name:
        return "entry point"
    return "registered"


def policy_label(name: str) -> str:
    """A short label for a policy name in figures: a model file's stem (a run folder's name),
    else the name."""
    kind = policy_kind(name)
    if kind not in MODEL_KINDS:
        return name
    p = Path(name.rstrip("/"))
    return p.name if p.is_dir() else p.stem


def results_label(name: str) -> str:
    """The label of a policy in relay-eval's results: the name as given, except that a model
    (file or run folder) gets one label however its path is typed: relative to the working
    folder when it lies under it, else absolute, without a trailing ``/``."""
    if policy_kind(name) not in MODEL_KINDS:
        return name
    path = Path(name).resolve()
    try:
        return str(path.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def is_entry_point(name: str) -> bool:
    """Whether a ``--policy`` name has the form ``module:callable``."""
    return bool(_SPEC.match(name))


def resolve_entry_point(spec: str) -> Callable[..., Any]:
    """The callable named by ``spec`` (``module:attribute``); ``ValueError`` naming what fails."""
    if not isinstance(spec, str) or not _SPEC.match(spec):
        raise ValueError(
            f"entry point: got {spec!r}; expected 'module:callable', e.g. 'my_pkg.policies:make'"
        )
    module_name, attr_path = spec.split(":")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(
            f"entry point {spec!r}: cannot import module {module_name!r} ({exc})"
        ) from None
    for part in attr_path.split("."):
        if not hasattr(obj, part):
            raise ValueError(
                f"entry point {spec!r}: {getattr(obj, '__name__', module_name)!r} has no "
                f"attribute {part!r}"
            )
        obj = getattr(obj, part)
    if not callable(obj):
        raise ValueError(
            f"entry point {spec!r}: {attr_path!r} is a {type(obj).__name__}, not callable"
        )
    return obj


def _takes_seed(factory: Callable[..., Any]) -> bool:
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return False
    return any(p.name == "seed" or p.kind is inspect.Parameter.VAR_KEYWORD for p in params)


def check_policy(policy: object, where: str) -> BatchPolicy:
    """``policy`` if it implements the BatchPolicy protocol; else a ``ValueError``."""
    missing = [m for m in ("reset_batch", "act_batch") if not callable(getattr(policy, m, None))]
    if not hasattr(policy, "action_type"):
        missing.insert(0, "action_type")
    if missing:
        raise ValueError(
            f"{where}: returned a {type(policy).__name__}, which does not implement the "
            f"BatchPolicy protocol (relay_gym.core.policy): missing {', '.join(missing)}"
        )
    action_type = policy.action_type  # type: ignore[attr-defined]
    if action_type not in ACTION_TYPES:
        raise ValueError(
            f"{where}: policy.action_type is {action_type!r}; allowed: "
            f"{' or '.join(map(repr, ACTION_TYPES))}"
        )
    return policy  # type: ignore[return-value]


def load_entry_point(spec: str, config: RelayConfig, seed: int | None = None) -> BatchPolicy:
    """Call the entry point ``spec`` with ``config`` (and ``seed=seed`` if it takes one and
    ``seed`` is not None); return the BatchPolicy it makes."""
    factory = resolve_entry_point(spec)
    if seed is not None and _takes_seed(factory):
        policy = factory(config, seed=seed)
    else:
        policy = factory(config)
    return check_policy(policy, f"entry point {spec!r}")


def resolve_policy(
    name: str, config: RelayConfig, seed: int = 0, deterministic: bool = True
) -> BatchPolicy:
    """The policy a ``--policy`` name denotes, for ``config``'s game:

    * a model file or a run folder (:func:`relay_gym.models.formats.find_model`): a
      model of one of the formats with its metadata, loaded by its format
      (``deterministic`` and ``seed`` apply to its actions);
    * ``module:callable``: an entry point (:func:`load_entry_point`, with ``seed``);
    * anything else: a registered policy (``relay_gym.evaluation.policies.make_policy``).

    Every failure is a ``ValueError`` naming the policy.
    """
    found = find_model(name)
    if found is not None:
        return found.format.load(found.path, config, deterministic, seed)
    kind = policy_kind(name)
    if kind == "entry point":
        return load_entry_point(name, config, seed=seed)
    from relay_gym.evaluation.policies import make_policy

    return make_policy(name, config, seed)
