"""The value checks of grid files (:mod:`relay_gym.sweep.grid`): lists of K and seeds, and
``steps``, one number of game steps or one per K.

``steps`` (top level, per algorithm, or an algorithm entry's own) is an integer >= 1, or a
mapping from K to one, ``{1: 1000000, 3: 2000000, 5: 3000000}``, which must give every K of
``agents`` (a K the grid does not train is allowed and unused). Anything else is a
:class:`GridError` naming the file and the key.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


class GridError(ValueError):
    """A grid file that cannot be run; the message names the file and the key."""


def fail(path: Path, key: str, message: str) -> GridError:
    """The :class:`GridError` of ``key`` in the grid file ``path``."""
    return GridError(f"grid {str(path)!r}: {key}: {message}")


def scenario_list(path: Path, key: str, value: Any, allowed: Sequence[str]) -> tuple[str, ...]:
    """One scenario name or a non-empty list of distinct ones, each of ``allowed``."""
    items = tuple(value if isinstance(value, list) else [value])
    if not items:
        raise fail(path, key, "is empty; give at least one scenario")
    for s in items:
        if s not in allowed:
            raise fail(path, key, f"got {s!r}; allowed: {', '.join(allowed)}")
    if len(set(items)) != len(items):
        raise fail(path, key, f"got {list(items)}; an entry appears twice")
    return items


def int_list(path: Path, key: str, value: Any, low: int) -> tuple[int, ...]:
    """One integer >= ``low`` or a non-empty list of distinct ones."""
    items = value if isinstance(value, list) else [value]
    if not items:
        raise fail(path, key, "is empty; give at least one value")
    out = []
    for v in items:
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise fail(path, key, f"got {v!r}; every entry must be an integer >= {low}")
        out.append(v)
    if len(set(out)) != len(out):
        raise fail(path, key, f"got {out}; an entry appears twice")
    return tuple(out)


def seeds(path: Path, value: Any) -> tuple[int, ...]:
    """``seeds``: a list (one number would read as that seed alone, not as a count)."""
    if not isinstance(value, list):
        raise fail(path, "seeds", f"got {value!r}; a list of seeds: [{value!r}] for that seed "
                   "alone, [0, 1, 2] for three seeds")  # fmt: skip
    return int_list(path, "seeds", value, 0)


def positive(path: Path, key: str, value: Any) -> int:
    """An integer >= 1."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise fail(path, key, f"got {value!r}; must be an integer >= 1")
    return value


def _k_of(key: Any) -> int | None:
    """K of a per-K mapping's key (YAML's 3, or JSON's "3"); None when it is not one."""
    if isinstance(key, str) and key.isdigit():
        key = int(key)
    return key if isinstance(key, int) and not isinstance(key, bool) and key >= 1 else None


def steps_value(path: Path, key: str, value: Any, agents: tuple[int, ...]
                ) -> tuple[int, tuple[tuple[int, int], ...]]:  # fmt: skip
    """``(steps, per_k)`` of a ``steps`` value (module docstring): one number gives
    ``(steps, ())``; a mapping gives its largest value and its (K, steps) pairs by K."""
    if not isinstance(value, Mapping):
        return positive(path, key, value), ()
    per_k: dict[int, int] = {}
    for k, v in value.items():
        K = _k_of(k)
        if K is None:
            raise fail(path, key, f"key {k!r}; a mapping of steps per K has K (an integer >= 1) "
                       "as keys")  # fmt: skip
        per_k[K] = positive(path, f"{key}.{K}", v)
    missing = [K for K in agents if K not in per_k]
    if missing:
        raise fail(path, key, f"no steps for K = {', '.join(map(str, missing))}; give every K "
                   f"of agents ({', '.join(map(str, agents))})")  # fmt: skip
    return max(per_k.values()), tuple(sorted(per_k.items()))
