"""The algorithm registry: one :class:`AlgorithmRecord` per ``relay-train --algo`` name.

A record says which framework trains the algorithm, which library class it is, whether it is
on- or off-policy, whether it takes ``--warm-start``, which action types it trains, and its
hyperparameters as a typed dataclass (in BenchMARL's manner: ``MappoConfig`` and friends), whose
fields are the keys of the settings' ``hyperparams`` mapping. Every list of algorithms is read
from here: relay-train's ``--algo`` choices and its framework registry
(:mod:`relay_gym.training.frameworks`), the grid reader, the learning curves, the docs' settings
table and the tests. Adding an SB3 algorithm is one record here plus one entry in the defaults
table (docs/extending.md shows it).

This module imports no training library: the library class is named ``"module:Class"`` and
imported by :meth:`AlgorithmRecord.library_class_object` when a run needs it.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from relay_gym.core.config import ACTION_TYPES


# ------------------------------------------------------------------------ hyperparameters
@dataclass(frozen=True)
class Hyperparams:
    """A typed hyperparameter record: each field is a key of ``hyperparams`` (None: not given,
    the defaults table's or the library's value). :meth:`check` is the one check of a
    ``hyperparams`` mapping's keys and value types, run before a run folder is touched."""

    open_keys: ClassVar[bool] = False
    """True: keys that are no field go on to the library's own check (SB3's many keyword
    arguments, checked against the class's signature); False: such keys are refused here."""
    elsewhere: ClassVar[dict[str, str]] = {}
    """Keys that another setting holds (key -> that setting): refused, naming it."""

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        """The declared keys."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def check(cls, data: Mapping[str, Any], where: str = "hyperparams") -> None:
        """``ValueError`` (one line, naming the key) for an unknown key (unless
        :attr:`open_keys`) or a value whose type is not the field's (an integral float such
        as ``1e5`` counts as an int, an int as a float; booleans are not numbers)."""
        hints = typing.get_type_hints(cls)
        names = cls.keys()
        for key, instead in cls.elsewhere.items():
            if key in data:
                raise ValueError(f"{where}.{key}: set by relay-train's {instead} (e.g. --set "
                                 f"{instead}={data[key]!r}); remove {where}.{key}")  # fmt: skip
        if not cls.open_keys:
            unknown = sorted(set(data) - set(names))
            if unknown:
                raise ValueError(f"{where}: unknown keys {unknown}; allowed: {', '.join(names)}")
        for f in dataclasses.fields(cls):
            if f.name not in data:
                continue
            value, hint = data[f.name], hints[f.name]
            if not _has_type(value, hint):
                raise ValueError(f"{where}.{f.name}: got {value!r}; allowed: {_type_name(hint)}")
            lo, hi = f.metadata.get("min"), f.metadata.get("max")
            items = value if isinstance(value, (list, tuple)) else [value]
            numbers = [v for v in items if isinstance(v, (int, float))]
            if any((lo is not None and v < lo) or (hi is not None and v > hi) for v in numbers):
                bounds = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
                raise ValueError(f"{where}.{f.name}: got {value!r}; allowed: "
                                 f"{_type_name(hint, null=False)} {bounds}")  # fmt: skip

    @classmethod
    def filled(cls, data: Mapping[str, Any], defaults: Mapping[str, Any]) -> Any:
        """The record of ``data`` over ``defaults`` (a value of None in ``data``: the
        default's), checked by :meth:`check`; an integral float of an integer field (``1e5``)
        is made an int, an int of a number field a float."""
        cls.check(data)
        hints = typing.get_type_hints(cls)
        values = {**defaults, **{k: v for k, v in data.items() if v is not None}}
        return cls(**{k: _as_type(v, hints[k]) for k, v in values.items()})


def _as_type(value: Any, hint: Any) -> Any:
    """``value`` (of the type ``hint``: :func:`_has_type`) as that type's Python value: ints of
    integer fields, floats of number fields, lists of list fields."""
    args = typing.get_args(hint) if typing.get_origin(hint) in (typing.Union, types.UnionType) \
        else (hint,)  # fmt: skip
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        return int(value) if int in args and float not in args else float(value)
    if isinstance(value, (list, tuple)):
        lists = [a for a in args if typing.get_origin(a) is list and typing.get_args(a)]
        return [_as_type(v, typing.get_args(lists[0])[0]) for v in value] if lists else list(value)
    return value


def _has_type(value: Any, hint: Any) -> bool:
    """Whether ``value`` is of the type ``hint`` (int, float, bool, str, list[...], dict[...],
    unions and None)."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        return any(_has_type(value, h) for h in typing.get_args(hint))
    if hint is type(None):
        return value is None
    if hint is bool:
        return isinstance(value, bool)
    if hint is int:
        if isinstance(value, float):
            return math.isfinite(value) and value.is_integer()
        return isinstance(value, int) and not isinstance(value, bool)
    if hint is float:
        return (
            isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        )
    if hint is str:
        return isinstance(value, str)
    if origin is list or hint is list:
        args = typing.get_args(hint)
        return isinstance(value, (list, tuple)) and all(
            _has_type(v, args[0]) for v in value if args
        )
    if origin is dict or hint is dict:
        return isinstance(value, Mapping)
    raise TypeError(f"hyperparameter type {hint!r} is not supported")  # pragma: no cover


_PLURAL = {int: "integers", float: "numbers", bool: "booleans", str: "names"}


def _type_name(hint: Any, null: bool = True) -> str:
    """``hint`` in words (``"an integer (or null)"``; without the null when not ``null``)."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        parts = [_type_name(h) for h in typing.get_args(hint) if h is not type(None)]
        return " or ".join(parts) + (" (or null)" if null else "")
    if origin is list:
        return f"a list of {_PLURAL[typing.get_args(hint)[0]]}"
    if origin is dict or hint is dict:
        return "a mapping"
    return {int: "an integer", float: "a number", bool: "true or false", str: "a name"}[hint]


def _doc(text: str = "", lo: float | None = None, hi: float | None = None) -> dict[str, Any]:
    """A field's metadata: its docs line and the bounds :meth:`Hyperparams.check` enforces
    (on every element of a list)."""
    limits = {k: v for k, v in (("min", lo), ("max", hi)) if v is not None}
    return {"doc": text, **limits} if text else limits


def _at_least_one(text: str = "") -> Any:
    return field(default=None, metadata=_doc(text, lo=1))


@dataclass(frozen=True)
class SB3OnPolicyHyperparams(Hyperparams):
    """SB3 PPO / A2C keyword arguments (others of the class's signature are checked by SB3)."""

    open_keys: ClassVar[bool] = True
    n_steps: int | None = field(default=None, metadata=_doc("steps per slot and update"))
    batch_size: int | None = None
    n_epochs: int | None = None
    learning_rate: float | str | None = field(
        default=None, metadata=_doc("a number, or lin_X: from X falling linearly to 0")
    )
    gamma: float | None = None
    gae_lambda: float | None = None
    clip_range: float | str | None = None
    ent_coef: float | None = None
    vf_coef: float | None = None
    max_grad_norm: float | None = None
    policy_kwargs: dict | None = field(default=None, metadata=_doc("e.g. {net_arch: [64, 64]}"))


@dataclass(frozen=True)
class SB3OffPolicyHyperparams(Hyperparams):
    """SB3 SAC / TD3 keyword arguments, plus rl-zoo3's ``noise_type`` and ``noise_std``."""

    open_keys: ClassVar[bool] = True
    learning_rate: float | str | None = None
    buffer_size: int | None = None
    learning_starts: int | None = None
    batch_size: int | None = None
    train_freq: int | list | None = None
    gradient_steps: int | None = None
    gamma: float | None = None
    tau: float | None = None
    ent_coef: float | str | None = field(default=None, metadata=_doc("SAC: a number or auto"))
    noise_type: str | None = field(default=None, metadata=_doc("TD3: normal or ornstein-uhlenbeck"))
    noise_std: float | None = None
    policy_kwargs: dict | None = None


@dataclass(frozen=True)
class BenchMARLHyperparams(Hyperparams):
    """BenchMARL runs: the collection batch and BenchMARL's own three configs."""

    frames_per_batch: int | None = field(default=None, metadata=_doc("frames per collection"))
    experiment: dict | None = field(default=None, metadata=_doc("ExperimentConfig fields"))
    algorithm: dict | None = field(default=None, metadata=_doc("the algorithm's config fields"))
    model: dict | None = field(default=None, metadata=_doc("MlpConfig fields"))


@dataclass(frozen=True)
class SetMappoHyperparams(Hyperparams):
    """The set trainer's PPO (one team-size-invariant policy across the stages' K)."""

    elsewhere: ClassVar[dict[str, str]] = {"eval_states": "eval.n_states",
                                           "heldout_seed": "eval.seed"}  # fmt: skip

    stage_agents: list[int] | None = _at_least_one("the K of the stages (--agents with several K)")
    stage_steps: int | None = _at_least_one("game steps per stage")
    stage_grow: int | None = field(
        default=None, metadata=_doc("stages per added K (0: every K from the first stage)", 0)
    )
    n_steps: int | None = _at_least_one("steps per game and iteration")
    epochs: int | None = _at_least_one()
    minibatches: int | None = _at_least_one()
    lr: float | None = None
    gae_lambda: float | None = None
    clip: float | None = None
    ent_coef: float | None = None
    vf_coef: float | None = None
    max_grad_norm: float | None = None
    hidden: int | None = _at_least_one()
    embed: int | None = _at_least_one()
    eval_agents: list[int] | None = _at_least_one("K evaluated besides the trained ones")
    best_min_success: float | None = field(
        default=None, metadata=_doc("the best model's success rate at every trained K", 0, 1)
    )


# ------------------------------------------------------------------------ the records
@dataclass(frozen=True)
class AlgorithmRecord:
    """One ``--algo``: everything relay-train, the grid reader and the docs need to know."""

    name: str
    """The ``--algo`` name."""
    framework: str
    """The framework that trains it (:data:`relay_gym.training.frameworks.FRAMEWORKS` name)."""
    library_class: str
    """``"module:Class"`` of the library's algorithm (SB3 class, BenchMARL config)."""
    on_policy: bool
    warm_start: bool
    """Takes ``--warm-start planner|baseline`` (an imitation of the expert before learning)."""
    hyperparams: type[Hyperparams]
    action_types: tuple[str, ...] = ACTION_TYPES
    """The action types it trains."""
    stochastic_actor: bool = True
    """The actor samples its actions (False: a deterministic actor with added noise)."""
    team_sizes: bool = False
    """Trains one policy on several K (``--agents`` with more than one K)."""
    description: str = ""

    def library_class_object(self) -> Any:
        """The library class (imported now; ``ImportError`` when the library is absent)."""
        module, name = self.library_class.split(":")
        return getattr(importlib.import_module(module), name)


_SB3_ON = SB3OnPolicyHyperparams
_SB3_OFF = SB3OffPolicyHyperparams
_CONTINUOUS = ("continuous",)

_RECORDS: dict[str, AlgorithmRecord] = {}


def register_algorithm(record: AlgorithmRecord) -> None:
    """Add ``record`` to the registry; ``ValueError`` if its name is taken or its action types
    are unknown."""
    if record.name in _RECORDS:
        raise ValueError(f"algorithm {record.name!r} is registered already")
    bad = [a for a in record.action_types if a not in ACTION_TYPES]
    if bad or not record.action_types:
        raise ValueError(f"algorithm {record.name!r}: action types {bad}; allowed: "
                         f"{', '.join(ACTION_TYPES)}")  # fmt: skip
    _RECORDS[record.name] = record


def unregister_algorithm(name: str) -> None:
    """Remove the record ``name`` (a test's toy algorithm); nothing if it is not there."""
    _RECORDS.pop(name, None)


for _record in (
    AlgorithmRecord("ppo", "sb3", "stable_baselines3:PPO", True, True, _SB3_ON,
                    description="SB3 PPO (slot or game view)"),
    AlgorithmRecord("a2c", "sb3", "stable_baselines3:A2C", True, True, _SB3_ON,
                    description="SB3 A2C (slot or game view)"),
    AlgorithmRecord("sac", "sb3", "stable_baselines3:SAC", False, True, _SB3_OFF, _CONTINUOUS,
                    description="SB3 SAC"),
    AlgorithmRecord("td3", "sb3", "stable_baselines3:TD3", False, True, _SB3_OFF, _CONTINUOUS,
                    stochastic_actor=False, description="SB3 TD3"),
    AlgorithmRecord("mappo", "benchmarl", "benchmarl.algorithms:MappoConfig", True, True,
                    BenchMARLHyperparams,
                    description="BenchMARL MAPPO: shared actor, centralized critic"),
    AlgorithmRecord("ippo", "benchmarl", "benchmarl.algorithms:IppoConfig", True, True,
                    BenchMARLHyperparams, description="BenchMARL IPPO: shared actor and critic"),
    AlgorithmRecord("maddpg", "benchmarl", "benchmarl.algorithms:MaddpgConfig", False, False,
                    BenchMARLHyperparams, _CONTINUOUS, stochastic_actor=False,
                    description="BenchMARL MADDPG: centralized critic on all actions"),
    AlgorithmRecord("masac", "benchmarl", "benchmarl.algorithms:MasacConfig", False, False,
                    BenchMARLHyperparams, description="BenchMARL MASAC"),
    AlgorithmRecord("set-mappo", "set", "relay_gym.training.set_train:SetAdapter", True, True,
                    SetMappoHyperparams, team_sizes=True,
                    description="the set trainer: one policy across team sizes"),
):  # fmt: skip
    register_algorithm(_record)


def algorithm_record(name: str) -> AlgorithmRecord:
    """The record of ``--algo name``; ``ValueError`` naming the allowed ones."""
    try:
        return _RECORDS[name]
    except KeyError:
        raise ValueError(f"--algo: got {name!r}; allowed: {', '.join(algorithm_names())}") from None


def algorithm_records() -> list[AlgorithmRecord]:
    """Every record, sorted by name."""
    return [_RECORDS[n] for n in sorted(_RECORDS)]


def algorithm_names(framework: str | None = None) -> list[str]:
    """The ``--algo`` names (of ``framework`` when given), sorted."""
    return [r.name for r in algorithm_records() if framework in (None, r.framework)]


def warm_start_algorithms() -> list[str]:
    """The algorithms that take ``--warm-start``, sorted."""
    return [r.name for r in algorithm_records() if r.warm_start]


def check_hyperparams(algo: str, hyperparams: Mapping[str, Any]) -> None:
    """The registry's check of ``hyperparams`` for ``algo`` (:meth:`Hyperparams.check`)."""
    algorithm_record(algo).hyperparams.check(hyperparams)


def algorithms_markdown() -> str:
    """The algorithm records as a Markdown table (the docs' table of ``--algo``): name,
    framework, library class, on/off-policy, ``--warm-start``, action types, hyperparameters."""
    lines = ["| --algo | framework | library class | policy | --warm-start | actions | "
             "hyperparams |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in algorithm_records():
        keys = ", ".join(r.hyperparams.keys()) + (", ..." if r.hyperparams.open_keys else "")
        cells = [f"`{r.name}`", r.framework, f"`{r.library_class}`",
                 "on" if r.on_policy else "off", "yes" if r.warm_start else "no",
                 ", ".join(r.action_types), keys]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
