"""The one registry of training frameworks: its checks, its trainer, and the shipped defaults
table.

:data:`FRAMEWORKS` lists a :class:`Framework` per library; which algorithms each trains comes
from the algorithm records (:mod:`relay_gym.training.algorithms`, their ``framework``). Adding a
framework is one :class:`Framework` entry and its trainer module, which provides
``check(settings: RunSettings) -> None`` (``ValueError`` for settings it cannot train, run before
anything is written) and ``train(settings: RunSettings, run: RunFolder, options: TrainOptions)
-> int`` (the exit status: :mod:`relay_gym.training.monitor`), named ``"module:function"`` and
imported only when a run of that framework starts.

*The defaults table* ``relay_gym/training/conf/defaults.yaml`` (:data:`DEFAULTS_TABLE`; its
layout and merge order: docs/training.md, "The defaults table") holds per-(algorithm, scenario,
K) partial settings mappings (any key but algo, scenario, agents, steps and seed): ``base``, then
``scenarios`` keyed by scenario or ``"*"`` and by K: ``"*"``, ``"A+"``, ``"A-B"`` or K. They are
merged from the most general to the most specific, which wins key by key: ``base``; scenario
``"*"`` before the named one; within each, K ``"*"``, open ranges, closed ranges (wider before
narrower), the exact K. With ``--warm-start EXPERT`` the algorithm's ``warm_start`` section
(``{base: ..., scenarios: ...}``, the fine-tune settings after an imitation) is merged after
them in the same manner. The result goes under ``--hyperparams`` and ``--set``; ``config.yaml``
records the entries used (``sources.defaults``, e.g. ``defaults.yaml ppo.iso.3``) and, per key,
which layer set it (``sources.set_by``).
"""

from __future__ import annotations

import functools
import importlib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from relay_gym.core.scenarios import SCENARIO_NAMES
from relay_gym.training import algorithms

if TYPE_CHECKING:  # pragma: no cover
    from relay_gym.training.setting_values import Layer
    from relay_gym.training.settings import RunSettings

#: The shipped defaults table (module docstring).
DEFAULTS_TABLE = Path(__file__).parent / "conf" / "defaults.yaml"
_RANGE = re.compile(r"^(\d+)-(\d+)$")
_OPEN = re.compile(r"^(\d+)\+$")


@dataclass(frozen=True)
class Framework:
    """One training library and what relay-train needs from it (module docstring)."""

    name: str
    """Short name (config.yaml's ``framework``; the records' ``framework``)."""
    trainer: str
    """``"module:function"`` of ``train(settings, run, options) -> int``."""
    check: str
    """``"module:function"`` of ``check(settings) -> None`` (``ValueError``)."""
    extra: str
    """The pip extra that installs it (named when its import fails)."""

    @property
    def algorithms(self) -> tuple[str, ...]:
        """relay-train ``--algo`` names it trains (from the algorithm records)."""
        return tuple(algorithms.algorithm_names(self.name))


FRAMEWORKS: tuple[Framework, ...] = (
    Framework(
        name="sb3",
        trainer="relay_gym.training.sb3_train:train",
        check="relay_gym.training.sb3_train:check",
        extra="sb3",
    ),
    Framework(
        name="benchmarl",
        trainer="relay_gym.training.marl:train",
        check="relay_gym.training.marl:check",
        extra="benchmarl",
    ),
    Framework(
        name="set",
        trainer="relay_gym.training.set_train:train",
        check="relay_gym.training.set_train:check",
        extra="benchmarl",
    ),
)


def algorithm_names() -> list[str]:
    """Every ``--algo`` name of the algorithm records, sorted."""
    return algorithms.algorithm_names()


def framework_of(algo: str) -> Framework:
    """The framework that trains ``algo``; ``ValueError`` naming the allowed ones."""
    record = algorithms.algorithm_record(algo)
    for fw in FRAMEWORKS:
        if fw.name == record.framework:
            return fw
    raise ValueError(f"--algo {algo}: its framework {record.framework!r} is not registered")


def _function(spec: str, fw: Framework) -> Callable[..., Any]:
    module, name = spec.split(":")
    try:
        return getattr(importlib.import_module(module), name)
    except ImportError as exc:
        raise ValueError(
            f"--algo: the {fw.name} framework is not installed ({exc}); install the "
            f"{fw.extra!r} extra (pip install -e '.[{fw.extra}]')"
        ) from None


def trainer_of(algo: str) -> Callable[..., int]:
    """The trainer function of ``algo`` (imported now; ``ValueError`` if it cannot be)."""
    fw = framework_of(algo)
    return _function(fw.trainer, fw)


def check_settings(settings: RunSettings) -> None:
    """The registry's checks of ``settings`` (the record's action types and warm start, the
    typed ``hyperparams``), then the framework's own (``ValueError``): run before a run folder
    is touched."""
    record = algorithms.algorithm_record(settings.algo)
    if settings.action_type not in record.action_types:
        allowed = " or ".join(record.action_types)
        raise ValueError(
            f"--action-type {settings.action_type}: {settings.algo} needs {allowed} actions "
            f"(give --action-type {record.action_types[0]})"
        )
    if settings.warm_start is not None and not record.warm_start:
        raise ValueError(
            f"--warm-start: {settings.algo} takes no warm start; allowed for: "
            f"{', '.join(algorithms.warm_start_algorithms())}"
        )
    algorithms.check_hyperparams(settings.algo, settings.hyperparams)
    fw = framework_of(settings.algo)
    _function(fw.check, fw)(settings)


# ------------------------------------------------------------------------------ the table
def _k_rank(key: Any, k: int) -> tuple[int, int] | None:
    """(specificity class, -width) of a K key that matches ``k``, None if it does not; a
    ``ValueError`` for a malformed key. Larger ranks are more specific."""
    if isinstance(key, bool):
        raise ValueError(f"defaults table: K key {key!r}; expected K, 'A-B', 'A+' or '*'")
    if isinstance(key, int) or (isinstance(key, str) and key.isdigit()):
        return (3, 0) if int(key) == k else None
    if key == "*":
        return (0, 0)
    if isinstance(key, str):
        m = _RANGE.match(key)
        if m:
            lo, hi = int(m.group(1)), int(m.group(2))
            if lo > hi:
                raise ValueError(f"defaults table: K range {key!r} is empty")
            return (2, -(hi - lo)) if lo <= k <= hi else None
        m = _OPEN.match(key)
        if m:
            return (1, 0) if k >= int(m.group(1)) else None
    raise ValueError(f"defaults table: K key {key!r}; expected K, 'A-B', 'A+' or '*'")


#: The sections of an algorithm's entry in the defaults table.
TABLE_SECTIONS = ("base", "scenarios", "warm_start")


@functools.lru_cache(maxsize=8)
def _read_table(path: str) -> dict[str, Any]:
    from relay_gym.training.setting_values import as_mapping, yaml_load

    try:
        data = yaml_load(Path(path).read_text()) or {}
    except Exception as exc:  # noqa: BLE001 - any unreadable table is one clear error
        raise ValueError(f"defaults table {path!r}: cannot read it ({exc})") from None
    data = as_mapping(f"defaults table {path!r}", data)
    for algo, entry in data.items():
        framework_of(algo)
        entry = as_mapping(f"defaults table: {algo}", entry, TABLE_SECTIONS)
        _check_section(algo, entry)
        warm = entry.get("warm_start")
        if warm is not None:
            if not algorithms.algorithm_record(algo).warm_start:
                raise ValueError(f"defaults table: {algo}.warm_start: {algo} takes no warm start")
            warm = as_mapping(f"defaults table: {algo}.warm_start", warm, ("base", "scenarios"))
            _check_section(f"{algo}.warm_start", warm)
    return data


def _check_section(where: str, entry: Mapping[str, Any]) -> None:
    from relay_gym.training.setting_values import as_mapping

    scenarios = as_mapping(f"defaults table: {where}.scenarios", entry.get("scenarios") or {})
    for scenario, by_k in scenarios.items():
        if scenario != "*" and scenario not in SCENARIO_NAMES:
            raise ValueError(
                f"defaults table: {where}.scenarios.{scenario}; allowed: "
                f"{', '.join(SCENARIO_NAMES)}, *"
            )
        if not isinstance(by_k, Mapping):
            raise ValueError(f"defaults table: {where}.scenarios.{scenario} is not a mapping")
        for key in by_k:
            _k_rank(key, 1)


def table_defaults(
    algo: str,
    scenario: str,
    k: int,
    table: str | Path | None = None,
    base_only: bool = False,
    warm_start: bool = False,
) -> list[Layer]:
    """The entries of the defaults table (:data:`DEFAULTS_TABLE` unless ``table``) that apply
    to (``algo``, ``scenario``, ``k``), most general first (module docstring), as settings
    layers named ``"<file> <algo>.<scenario>.<K key>"``; with ``base_only`` the ``base``
    entries alone. With ``warm_start`` the entries of the algorithm's ``warm_start`` section
    follow, named ``"<file> <algo>.warm_start.<...>"``. ``ValueError`` for a bad table."""
    path = Path(table) if table is not None else DEFAULTS_TABLE
    entry = _read_table(str(path)).get(algo) or {}
    layers = _section_layers(entry, f"{path.name} {algo}", scenario, k, base_only)
    if warm_start:
        warm = entry.get("warm_start") or {}
        layers += _section_layers(warm, f"{path.name} {algo}.warm_start", scenario, k, base_only)
    return layers


def _section_layers(
    entry: Mapping[str, Any], name: str, scenario: str, k: int, base_only: bool
) -> list[Layer]:
    from relay_gym.training.setting_values import Layer

    layers = []
    if entry.get("base"):
        layers.append(Layer(f"{name}.base", entry["base"]))
    scenarios = {} if base_only else entry.get("scenarios") or {}
    for sc in ("*", scenario):
        by_k = scenarios.get(sc) or {}
        ranked = []
        for key, value in by_k.items():
            rank = _k_rank(key, k)
            if rank is not None:
                ranked.append((rank, str(key), value))
        for _, key, value in sorted(ranked, key=lambda r: r[0]):
            layers.append(Layer(f"{name}.{sc}.{key}", value or {}))
    return layers
