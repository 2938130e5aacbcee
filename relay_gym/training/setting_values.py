"""The value types of the settings: YAML numbers, the one-line checks of a value, the parts of a
run's settings (:class:`EvalSettings`, :class:`WarmStartSettings`, the aids) and the device
(:mod:`relay_gym.training.settings` declares the run's fields with them)."""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

from relay_gym.training.aids import TrainingAids

#: Seed of the held-out states of the periodic evaluation (not the evaluation sets' seed); the
#: one definition.
HELDOUT_SEED = 31_415
#: The experts a warm start imitates (``--warm-start``); the one definition.
EXPERTS = ("baseline", "planner")
#: ``--device``: ``auto`` (cuda:0 when torch sees a GPU, else cpu), ``cpu``, ``cuda``, ``cuda:N``.
DEVICE_PATTERN = re.compile(r"^(auto|cpu|cuda(:[0-9]+)?)$")


# ------------------------------------------------------------------------------------ YAML
class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader that also reads exponents without a dot or sign as floats."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def yaml_load(text: str) -> Any:
    """``text`` read as YAML (safe tags only), with ``1e-4``, ``1e5`` and ``2.5E3`` as floats;
    ``yaml.YAMLError`` when it is not YAML."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass


# ------------------------------------------------------------------------------------ values
def dotted(prefix: str, name: str) -> str:
    return f"{prefix}{name}"


def as_int(name: str, value: Any, minimum: int) -> int:
    """``value`` as an int >= ``minimum`` (an integral float such as ``1e5`` counts);
    ``ValueError`` naming ``name`` otherwise (booleans are not numbers here)."""
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name}: got {value!r}; allowed: an integer >= {minimum}")
    return value


def as_float(name: str, value: Any) -> float:
    """``value`` as a finite float (ints count); ``ValueError`` naming ``name`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name}: got {value!r}; allowed: a finite number")
    return float(value)


def as_choice(name: str, value: Any, allowed: Sequence[str]) -> str:
    """``value`` if it is one of ``allowed``; ``ValueError`` naming ``name`` otherwise."""
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name}: got {value!r}; allowed: {', '.join(allowed)}")
    return value


def as_mapping(name: str, value: Any, allowed: Sequence[str] | None = None) -> dict[str, Any]:
    """``value`` as a dict with string keys (of ``allowed``, when given); ``ValueError``."""
    if not isinstance(value, Mapping):
        raise ValueError(f"{name}: got {value!r}; expected a mapping")
    bad = [k for k in value if not isinstance(k, str)]
    if bad:
        raise ValueError(f"{name}: keys must be names, got {bad!r}")
    if allowed is not None:
        unknown = sorted(set(value) - set(allowed))
        if unknown:
            raise ValueError(f"{name}: unknown keys {unknown}; allowed: {', '.join(allowed)}")
    return dict(value)


def field_names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


# ------------------------------------------------------------------------------------ parts
@dataclass(frozen=True)
class EvalSettings:
    """The periodic evaluation on held-out states (:mod:`relay_gym.training.heldout`)."""

    every: int = 50_000
    """Game steps between evaluations."""
    n_states: int = 200
    """Held-out states (0: no periodic evaluation, no best model by V)."""
    seed: int = HELDOUT_SEED
    """Seed of the held-out states."""

    @classmethod
    def from_dict(cls, data: Any, where: str = "eval") -> EvalSettings:
        """From a mapping with any of the fields; ``ValueError`` for unknown keys or values."""
        d = {**dataclasses.asdict(cls()), **as_mapping(where, data, field_names(cls))}
        return cls(every=as_int(f"{where}.every", d["every"], 1),
                   n_states=as_int(f"{where}.n_states", d["n_states"], 0),
                   seed=as_int(f"{where}.seed", d["seed"], 0))  # fmt: skip


@dataclass(frozen=True)
class WarmStartSettings:
    """The warm start of a new model (:mod:`relay_gym.training.warm_start`: one demonstrations
    type, one fit loop), taken by the algorithms whose record says so: SB3 on the slot view,
    BenchMARL MAPPO and IPPO, the set trainer."""

    expert: str = "baseline"
    """Whose actions are imitated: baseline | planner."""
    n_states: int = 4000
    """Demonstration episodes."""
    epochs: int = 10
    batch_size: int = 4096
    learning_rate: float = 1e-3
    log_std: float = -1.0
    """Log standard deviation of a continuous actor after the warm start (PPO, A2C, the set
    trainer; MAPPO and IPPO: the log of the TanhNormal scale it is fitted to)."""

    @classmethod
    def from_dict(cls, data: Any, where: str = "warm_start") -> WarmStartSettings | None:
        """None for null / false, the defaults for true, else from a mapping (``ValueError``)."""
        if data is None or data is False:
            return None
        if data is True:
            return cls()
        d = {**dataclasses.asdict(cls()), **as_mapping(where, data, field_names(cls))}
        return cls(expert=as_choice(f"{where}.expert", d["expert"], EXPERTS),
                   n_states=as_int(f"{where}.n_states", d["n_states"], 1),
                   epochs=as_int(f"{where}.epochs", d["epochs"], 1),
                   batch_size=as_int(f"{where}.batch_size", d["batch_size"], 1),
                   learning_rate=as_float(f"{where}.learning_rate", d["learning_rate"]),
                   log_std=as_float(f"{where}.log_std", d["log_std"]))  # fmt: skip


def aids_from_dict(data: Any, where: str = "aids") -> TrainingAids:
    """The aids of a settings mapping (``{bonus, curriculum}``, each a mapping, true or null);
    ``ValueError`` for anything else."""
    if data is None:
        return TrainingAids()
    d = as_mapping(where, data, ("bonus", "curriculum"))
    for name in ("bonus", "curriculum"):
        value = d.get(name)
        if isinstance(value, Mapping):
            as_mapping(f"{where}.{name}", value)
    try:
        return TrainingAids.from_dict(d)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None


def positive_float(name: str, value: Any) -> float:
    x = as_float(name, value)
    if x <= 0:
        raise ValueError(f"{name}: got {value!r}; allowed: a number > 0")
    return x


def check_device_name(name: str, value: Any) -> str:
    """``value`` if it is a device name (auto, cpu, cuda, cuda:N); else ``ValueError``."""
    if not isinstance(value, str) or not DEVICE_PATTERN.match(value):
        raise ValueError(f"{name}: got {value!r}; allowed: auto, cpu, cuda, cuda:N")
    return value


def resolve_device(device: str) -> str:
    """The torch device of the ``device`` setting: ``auto`` -> ``"cuda:0"`` when torch sees a
    GPU, else ``"cpu"``; ``cuda`` -> ``"cuda:0"``; ``cpu`` and ``cuda:N`` as given.
    ``ValueError`` (one line) for a malformed name or a GPU this machine does not have."""
    check_device_name("--device", device)
    if device == "cpu":
        return "cpu"
    try:
        import torch

        count = torch.cuda.device_count() if torch.cuda.is_available() else 0
    except ImportError:
        count = 0
    if device == "auto":
        return "cuda:0" if count else "cpu"
    index = int(device.partition(":")[2] or 0)
    if index >= count:
        seen = f"{count} GPU{'s' if count != 1 else ''}" if count else "no GPU"
        raise ValueError(
            f"--device {device}: this machine has {seen} that torch can use; give --device cpu "
            "or auto (a --resume may change the device)"
        )
    return f"cuda:{index}"


@dataclass(frozen=True)
class Layer:
    """One layer of the settings: a partial mapping and where it came from."""

    source: str
    data: Mapping[str, Any]
