"""What a training run is: :class:`RunSettings`, one frozen, typed value, declared once.

Each setting is one field of :class:`RunSettings`, declared with its default, its allowed
values and its description (the field's metadata); :meth:`RunSettings.from_dict`,
:meth:`RunSettings.to_dict` and the settings reference of the docs (:func:`settings_reference`)
are derived from that declaration. ``RUN_DIR/config.yaml`` records them under ``settings``.

:func:`relay_gym.training.loader.load_settings` builds them in layers, each later one winning
key by key:

1. the field defaults of :class:`RunSettings` (the common defaults);
2. the shipped defaults table (:mod:`relay_gym.training.frameworks`): the algorithm's base
   entry, then the entries matching the scenario and K; with ``--warm-start EXPERT`` also the
   entries of the algorithm's ``warm_start`` section (the fine-tune settings);
3. the hyperparameter file (``--hyperparams FILE``: any key above but the command-line ones,
   plus ``algo`` (must match) and ``comment``);
4. ``--view``, ``--critic``, ``--action-type``, ``--device``;
5. ``--set key=value`` (dotted keys reach into mappings: ``hyperparams.learning_rate=1e-4``);
6. ``--warm-start EXPERT``: ``warm_start.expert``.

Every value is read as YAML by :func:`yaml_load`, which also reads ``1e-4`` and ``1e5`` as
numbers (plain YAML 1.1 needs a dot and a signed exponent). Unknown keys are refused at every
level (``n_game``, ``eval.n_state``, ``aids.bonus.shares``, ``warm_start.epoch``); the
algorithm's ``hyperparams`` are checked by its record's typed dataclass
(:mod:`relay_gym.training.algorithms`) and then by its framework
(:func:`relay_gym.training.frameworks.check_settings`). Every failure is one ``ValueError``
naming the key, the value and what is allowed.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import yaml

from relay_gym.core.config import ACTION_TYPES
from relay_gym.core.scenarios import SCENARIO_NAMES
from relay_gym.training.aids import TrainingAids

#: Seed of the held-out states of the periodic evaluation (not the evaluation sets' seed); the
#: one definition.
HELDOUT_SEED = 31_415
#: Settings given by command-line options only (not by a file or --set).
COMMAND_LINE_KEYS = ("algo", "scenario", "agents", "steps", "seed")
VIEWS = ("slot", "game")
CRITICS = ("local", "global")
OBSERVATIONS = ("local", "maddpg", "global", "set")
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
def _where(prefix: str, name: str) -> str:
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


def _field_names(cls: type) -> tuple[str, ...]:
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
        d = {**dataclasses.asdict(cls()), **as_mapping(where, data, _field_names(cls))}
        return cls(every=as_int(f"{where}.every", d["every"], 1),
                   n_states=as_int(f"{where}.n_states", d["n_states"], 0),
                   seed=as_int(f"{where}.seed", d["seed"], 0))  # fmt: skip


@dataclass(frozen=True)
class WarmStartSettings:
    """The warm start of a new model: SB3 on the slot view (:mod:`relay_gym.training.imitation`),
    BenchMARL MAPPO and IPPO (:mod:`relay_gym.training.marl_warm_start`), the set trainer
    (:mod:`relay_gym.training.set_warm_start`)."""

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
        d = {**dataclasses.asdict(cls()), **as_mapping(where, data, _field_names(cls))}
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


# ------------------------------------------------------------------------------------ the run
def setting(
    default: Any = dataclasses.MISSING,
    doc: str = "",
    *,
    read: Any = None,
    write: Any = None,
    option: str | None = None,
    allowed: str = "",
    default_factory: Any = dataclasses.MISSING,
) -> Any:
    """A field of :class:`RunSettings`: its default, ``doc`` (the settings reference's text),
    ``read(name, value, where) -> value`` (checks and converts; ``ValueError``), ``write(value)
    -> plain value`` (config.yaml), the command-line ``option`` that sets it (named in errors)
    and ``allowed`` (the reference's "allowed" column)."""
    meta = {"doc": doc, "read": read, "write": write, "option": option, "allowed": allowed}
    if default_factory is not dataclasses.MISSING:
        return field(default_factory=default_factory, metadata=meta)
    return field(default=default, metadata=meta)


def _int_at_least(minimum: int) -> Any:
    return lambda name, value, where: as_int(name, value, minimum)


def _one_of(allowed: Sequence[str]) -> Any:
    return lambda name, value, where: as_choice(name, value, allowed)


def _read_positive(name: str, value: Any, where: str) -> float:
    return _positive_float(name, value)


def _read_device(name: str, value: Any, where: str) -> str:
    if not isinstance(value, str) or not DEVICE_PATTERN.match(value):
        raise ValueError(f"{name}: got {value!r}; allowed: auto, cpu, cuda, cuda:N")
    return value


def _read_hyperparams(name: str, value: Any, where: str) -> dict[str, Any]:
    return {} if value is None else copy.deepcopy(as_mapping(name, value))


def _read_eval(name: str, value: Any, where: str) -> EvalSettings:
    return value if isinstance(value, EvalSettings) else EvalSettings.from_dict(value or {}, name)


def _read_aids(name: str, value: Any, where: str) -> TrainingAids:
    return value if isinstance(value, TrainingAids) else aids_from_dict(value, name)


def _read_warm_start(name: str, value: Any, where: str) -> WarmStartSettings | None:
    if isinstance(value, WarmStartSettings):
        return value
    return WarmStartSettings.from_dict(value, name)


def _write_part(value: Any) -> Any:
    if value is None:
        return None
    if isinstance(value, TrainingAids):
        return value.as_dict()
    return dataclasses.asdict(value)


@dataclass(frozen=True)
class RunSettings:
    """One training run, fully resolved: each field declared once, with its default, check and
    description (:func:`setting`; :func:`settings_reference` lists them). Frozen: change it
    with :meth:`replace`. ``hyperparams`` is the algorithm's own mapping (its record and its
    framework check it); treat it as read-only (:meth:`hyperparams_copy` gives a copy)."""

    algo: str = setting(doc="the algorithm (--algo)", option="--algo", allowed="the --algo names")
    scenario: str = setting(
        "iso",
        "the scenario (--scenario)",
        read=_one_of(SCENARIO_NAMES),
        option="--scenario",
        allowed=", ".join(SCENARIO_NAMES),
    )
    agents: int = setting(
        3,
        "the drones K (--agents)",
        read=_int_at_least(1),
        option="--agents",
        allowed="an integer >= 1",
    )
    steps: int = setting(
        100_000,
        "training length in game steps (--steps)",
        read=_int_at_least(1),
        option="--steps",
        allowed="an integer >= 1",
    )
    seed: int = setting(
        0, "the seed (--seed)", read=_int_at_least(0), option="--seed", allowed="an integer >= 0"
    )
    view: str = setting(
        "slot",
        "slot: one policy shared by the drones; game: one centralized "
        "policy on the global state (SB3; BenchMARL runs are slot)",
        read=_one_of(VIEWS),
        option="--view",
        allowed=", ".join(VIEWS),
    )
    critic: str = setting(
        "local",
        "global: the value network sees the global state (SB3 PPO / A2C on the slot view)",
        read=_one_of(CRITICS),
        option="--critic",
        allowed=", ".join(CRITICS),
    )
    action_type: str = setting(
        "discrete",
        "the drones' actions",
        read=_one_of(ACTION_TYPES),
        option="--action-type",
        allowed=", ".join(ACTION_TYPES),
    )
    observation: str = setting(
        "local",
        "the drone's observation",
        read=_one_of(OBSERVATIONS),
        allowed=", ".join(OBSERVATIONS),
    )
    n_games: int = setting(
        64, "games played in parallel", read=_int_at_least(1), allowed="an integer >= 1"
    )
    horizon_factor: float = setting(
        1.0,
        "C_time of the training game's T_max (evaluation uses 1.5)",
        read=_read_positive,
        allowed="a number > 0",
    )
    checkpoint_every: int = setting(
        100_000, "game steps between checkpoints", read=_int_at_least(1), allowed="an integer >= 1"
    )
    threads: int = setting(
        1,
        "torch threads of the trainer (the small networks of the "
        "defaults gain from 2 only on cores that nothing else uses)",
        read=_int_at_least(1),
        allowed="an integer >= 1",
    )
    device: str = setting(
        "auto",
        "where the networks train (--device); a new run or a resume "
        "resolves auto to cuda:0 when torch sees a GPU, else cpu",
        read=_read_device,
        option="--device",
        allowed="auto, cpu, cuda, cuda:N",
    )
    hyperparams: Mapping[str, Any] = setting(
        doc="the algorithm's own keyword arguments (its record's typed dataclass; SB3: the "
        "class's arguments and policy_kwargs; BenchMARL: frames_per_batch, experiment, "
        "algorithm, model)", read=_read_hyperparams, write=copy.deepcopy, allowed="a mapping",
        default_factory=dict)  # fmt: skip
    eval: EvalSettings = setting(
        doc="the periodic evaluation on held-out states: {every, n_states, seed}",
        read=_read_eval,
        write=_write_part,
        allowed="a mapping",
        default_factory=EvalSettings,
    )
    aids: TrainingAids = setting(
        doc="the training aids {bonus, curriculum} (each a mapping, true or null)",
        read=_read_aids,
        write=_write_part,
        allowed="a mapping or null",
        default_factory=TrainingAids,
    )
    warm_start: WarmStartSettings | None = setting(
        None, "null: from scratch; else the imitation of an expert before learning "
        "(--warm-start): {expert, n_states, epochs, batch_size, learning_rate, log_std}",
        read=_read_warm_start, write=_write_part, option="--warm-start",
        allowed="null or a mapping")  # fmt: skip

    # ---------------------------------------------------------------- conversions
    @classmethod
    def keys(cls) -> tuple[str, ...]:
        """The top-level keys of a settings mapping."""
        return _field_names(cls)

    @classmethod
    def from_dict(cls, data: Any, where: str = "settings") -> RunSettings:
        """Strictly from a mapping (missing keys take the field defaults, ``algo`` excepted):
        ``ValueError`` naming the first unknown key or bad value."""
        d = as_mapping(where, data, cls.keys())
        if "algo" not in d or not isinstance(d["algo"], str):
            raise ValueError(f"{where}: 'algo' missing or not a name (got {d.get('algo')!r})")
        p = "" if where == "settings" else f"{where}."
        values: dict[str, Any] = {}
        for f in dataclasses.fields(cls):
            if f.name in d:
                raw = d[f.name]
            elif f.default_factory is not dataclasses.MISSING:
                raw = f.default_factory()
            else:
                raw = f.default
            read = f.metadata["read"]
            name = f.metadata["option"] or _where(p, f.name)
            values[f.name] = raw if read is None else read(name, raw, p)
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        """The plain mapping config.yaml records; ``from_dict(to_dict())`` gives it back."""
        out = {}
        for f in dataclasses.fields(self):
            value, write = getattr(self, f.name), f.metadata["write"]
            out[f.name] = value if write is None else write(value)
        return out

    def replace(self, **changes: Any) -> RunSettings:
        """A copy with ``changes`` (checked as :meth:`from_dict` checks)."""
        return RunSettings.from_dict({**self.to_dict(), **changes})

    def hyperparams_copy(self) -> dict[str, Any]:
        """A deep copy of ``hyperparams`` (libraries may change what they are given)."""
        return copy.deepcopy(dict(self.hyperparams))

    @property
    def is_slot_view(self) -> bool:
        return self.view == "slot"

    @property
    def recipe(self) -> str:
        """``"from scratch"`` or ``"warm start from the planner"`` (:func:`recipe_label`)."""
        return recipe_label(self.warm_start)


def recipe_label(warm_start: WarmStartSettings | Mapping[str, Any] | None) -> str:
    """How a model was trained, in words, from its ``warm_start`` setting (a
    :class:`WarmStartSettings`, its mapping as config.yaml records it, or None):
    ``"from scratch"`` or ``"warm start from the planner"`` / ``"... the baseline"``."""
    if warm_start is None or warm_start is False:
        return "from scratch"
    expert = warm_start.get("expert", "baseline") if isinstance(warm_start, Mapping) else (
        warm_start.expert)  # fmt: skip
    return f"warm start from the {expert}"


def settings_reference() -> list[dict[str, str]]:
    """The settings reference, one row per field of :class:`RunSettings` as declared: ``key``,
    ``default`` (YAML), ``allowed``, ``option`` (the command-line option, or "") and ``doc``;
    what the docs' settings table shows."""
    rows = []
    for f in dataclasses.fields(RunSettings):
        if f.default_factory is not dataclasses.MISSING:
            write = f.metadata["write"]
            value = f.default_factory()
            default: Any = value if write is None else write(value)
        else:
            default = None if f.default is dataclasses.MISSING else f.default
        rows.append({
            "key": f.name,
            "default": "(required)" if f.name == "algo" else yaml.safe_dump(
                default, default_flow_style=True, width=1000).strip().removesuffix("...").strip(),
            "allowed": f.metadata["allowed"],
            "option": f.metadata["option"] or "",
            "doc": f.metadata["doc"],
        })  # fmt: skip
    return rows


def settings_reference_markdown() -> str:
    """:func:`settings_reference` as a Markdown table (key, default, allowed, option, meaning)."""
    lines = ["| key | default | allowed | option | meaning |", "|---|---|---|---|---|"]
    for row in settings_reference():
        cells = [f"`{row['key']}`", f"`{row['default']}`", row["allowed"],
                 f"`{row['option']}`" if row["option"] else "", row["doc"]]  # fmt: skip
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def resolve_device(device: str) -> str:
    """The torch device of the ``device`` setting: ``auto`` -> ``"cuda:0"`` when torch sees a
    GPU, else ``"cpu"``; ``cuda`` -> ``"cuda:0"``; ``cpu`` and ``cuda:N`` as given.
    ``ValueError`` (one line) for a malformed name or a GPU this machine does not have."""
    _read_device("--device", device, "")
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


def _positive_float(name: str, value: Any) -> float:
    x = as_float(name, value)
    if x <= 0:
        raise ValueError(f"{name}: got {value!r}; allowed: a number > 0")
    return x


#: Defaults of the command-line options of a new run (the fields' defaults).
COMMAND_LINE_DEFAULTS: dict[str, Any] = {
    f.name: f.default for f in dataclasses.fields(RunSettings) if f.name in COMMAND_LINE_KEYS[1:]
}
#: ``--defaults``: every matching entry of the defaults table, or the algorithm's base alone.
DEFAULTS_CHOICES = ("tuned", "base")
#: Names that moved to :mod:`relay_gym.training.loader` (the layers of a command line).
_MOVED_TO_LOADER = ("TrainArgs", "Layer", "command_layers", "merge_layers", "settings_diff",
                    "parse_override", "override_layer", "read_settings_file", "deep_merge",
                    "leaf_paths")  # fmt: skip


def __getattr__(name: str) -> Any:
    """The command-line layers' names, kept importable from here."""
    if name in _MOVED_TO_LOADER:
        from relay_gym.training import loader

        return getattr(loader, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
