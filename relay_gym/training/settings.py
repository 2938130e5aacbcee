"""What a training run is: :class:`RunSettings`, one frozen, typed value, and its one loader.

A run's settings (what ``RUN_DIR/config.yaml`` records under ``settings``)::

    algo, scenario, agents, steps, seed   the command line (--algo, --scenario, --agents, ...)
    view            slot | game (SB3; BenchMARL runs are "slot": one actor shared by the drones)
    critic          local | global (SB3 PPO / A2C on the slot view)
    action_type     discrete | continuous
    observation     the drone's observation: local | maddpg | global
    n_games         games played in parallel
    horizon_factor  C_time of the training game's T_max (default 1.0; evaluation uses 1.5)
    checkpoint_every  game steps between checkpoints
    threads         torch threads of the trainer (default 1; the small networks of the
                    defaults gain from 2 only on cores that nothing else uses)
    hyperparams     the algorithm's own keyword arguments, a mapping its framework checks
                    (SB3: the class's arguments and policy_kwargs; BenchMARL: frames_per_batch,
                    experiment, algorithm, model)
    eval            {every, n_states, seed}: the periodic evaluation (:class:`EvalSettings`)
    aids            {bonus, curriculum} (:class:`relay_gym.training.aids.TrainingAids`)
    warm_start      null or {expert, n_states, epochs, ...} (:class:`WarmStartSettings`)

:func:`relay_gym.training.loader.load_settings` builds them in layers, each later one winning
key by key:

1. the field defaults of :class:`RunSettings` (the common defaults);
2. the shipped defaults table (:mod:`relay_gym.training.frameworks`): the algorithm's base
   entry, then the entries matching the scenario and K;
3. the hyperparameter file (``--hyperparams FILE``: any key above but the command-line ones,
   plus ``algo`` (must match) and ``comment``);
4. ``--view``, ``--critic``, ``--action-type``;
5. ``--set key=value`` (dotted keys reach into mappings: ``hyperparams.learning_rate=1e-4``).

Every value is read as YAML by :func:`yaml_load`, which also reads ``1e-4`` and ``1e5`` as
numbers (plain YAML 1.1 needs a dot and a signed exponent). Unknown keys are refused at every
level (``n_game``, ``eval.n_state``, ``aids.bonus.shares``, ``warm_start.epoch``); the
algorithm's ``hyperparams`` are checked by its framework (:func:`frameworks.check_settings`).
Every failure is one ``ValueError`` naming the key, the value and what is allowed.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from relay_gym.core.config import ACTION_TYPES, SCENARIOS
from relay_gym.training.aids import TrainingAids

#: Seed of the held-out states of the periodic evaluation (not the evaluation sets' seed).
HELDOUT_SEED = 31_415
#: Settings given by command-line options only (not by a file or --set).
COMMAND_LINE_KEYS = ("algo", "scenario", "agents", "steps", "seed")
#: Defaults of the command-line options of a new run.
COMMAND_LINE_DEFAULTS: dict[str, Any] = {"scenario": "iso", "agents": 3, "steps": 100_000,
                                         "seed": 0}  # fmt: skip
VIEWS = ("slot", "game")
CRITICS = ("local", "global")
OBSERVATIONS = ("local", "maddpg", "global", "set")
EXPERTS = ("baseline", "planner")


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
@dataclass(frozen=True)
class RunSettings:
    """One training run, fully resolved (module docstring). Frozen: change it with
    :meth:`replace`. ``hyperparams`` is the algorithm's own mapping (its framework checks it);
    treat it as read-only (:meth:`hyperparams_copy` gives a copy to hand to a library)."""

    algo: str
    scenario: str = "iso"
    agents: int = 3
    steps: int = 100_000
    seed: int = 0
    view: str = "slot"
    critic: str = "local"
    action_type: str = "discrete"
    observation: str = "local"
    n_games: int = 64
    horizon_factor: float = 1.0
    checkpoint_every: int = 100_000
    threads: int = 1
    hyperparams: Mapping[str, Any] = field(default_factory=dict)
    eval: EvalSettings = field(default_factory=EvalSettings)
    aids: TrainingAids = field(default_factory=TrainingAids)
    warm_start: WarmStartSettings | None = None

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
        base = {f.name: f.default for f in dataclasses.fields(cls)
                if f.default is not dataclasses.MISSING}  # fmt: skip
        d = {**base, **d}
        p = "" if where == "settings" else f"{where}."
        hp = d.get("hyperparams")
        hp = {} if hp is None else as_mapping(_where(p, "hyperparams"), hp)
        return cls(
            algo=d["algo"],
            scenario=as_choice("--scenario", d["scenario"], SCENARIOS),
            agents=as_int("--agents", d["agents"], 1),
            steps=as_int("--steps", d["steps"], 1),
            seed=as_int("--seed", d["seed"], 0),
            view=as_choice("--view", d["view"], VIEWS),
            critic=as_choice("--critic", d["critic"], CRITICS),
            action_type=as_choice("--action-type", d["action_type"], ACTION_TYPES),
            observation=as_choice(_where(p, "observation"), d["observation"], OBSERVATIONS),
            n_games=as_int(_where(p, "n_games"), d["n_games"], 1),
            horizon_factor=_positive_float(_where(p, "horizon_factor"), d["horizon_factor"]),
            checkpoint_every=as_int(_where(p, "checkpoint_every"), d["checkpoint_every"], 1),
            threads=as_int(_where(p, "threads"), d["threads"], 1),
            hyperparams=copy.deepcopy(hp),
            eval=EvalSettings.from_dict(d.get("eval", {}), _where(p, "eval")),
            aids=aids_from_dict(d.get("aids"), _where(p, "aids")),
            warm_start=WarmStartSettings.from_dict(d.get("warm_start"), _where(p, "warm_start")),
        )

    def to_dict(self) -> dict[str, Any]:
        """The plain mapping config.yaml records; ``from_dict(to_dict())`` gives it back."""
        return {
            "algo": self.algo, "scenario": self.scenario, "agents": self.agents,
            "steps": self.steps, "seed": self.seed, "view": self.view, "critic": self.critic,
            "action_type": self.action_type, "observation": self.observation,
            "n_games": self.n_games, "horizon_factor": self.horizon_factor,
            "checkpoint_every": self.checkpoint_every, "threads": self.threads,
            "hyperparams": copy.deepcopy(dict(self.hyperparams)),
            "eval": dataclasses.asdict(self.eval),
            "aids": self.aids.as_dict(),
            "warm_start": None if self.warm_start is None else dataclasses.asdict(self.warm_start),
        }  # fmt: skip

    def replace(self, **changes: Any) -> RunSettings:
        """A copy with ``changes`` (checked as :meth:`from_dict` checks)."""
        return RunSettings.from_dict({**self.to_dict(), **changes})

    def hyperparams_copy(self) -> dict[str, Any]:
        """A deep copy of ``hyperparams`` (libraries may change what they are given)."""
        return copy.deepcopy(dict(self.hyperparams))

    @property
    def is_slot_view(self) -> bool:
        return self.view == "slot"


def _positive_float(name: str, value: Any) -> float:
    x = as_float(name, value)
    if x <= 0:
        raise ValueError(f"{name}: got {value!r}; allowed: a number > 0")
    return x


# ------------------------------------------------------------------------------------ layers
def deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` updated by ``over``, recursively for mappings (copies; inputs unchanged)."""
    out = copy.deepcopy(dict(base))
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def leaf_paths(data: Mapping[str, Any], prefix: str = "") -> list[str]:
    """The dotted paths of the non-mapping values of ``data`` (an empty mapping is a leaf)."""
    out = []
    for key, value in data.items():
        path = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            out += leaf_paths(value, path + ".")
        else:
            out.append(path)
    return out


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b=value"`` -> (["a", "b"], value read by :func:`yaml_load`); ``ValueError``."""
    if "=" not in text or text.startswith("="):
        raise ValueError(f"--set: got {text!r}; expected key=value (e.g. hyperparams.gamma=0.99)")
    key, raw = text.split("=", 1)
    path = key.split(".")
    if any(not part for part in path):
        raise ValueError(f"--set {text!r}: empty part in the key {key!r}")
    try:
        value = yaml_load(raw) if raw != "" else ""
    except yaml.YAMLError as exc:
        msg = str(exc).replace("\n", " ")
        raise ValueError(f"--set {text!r}: value is not valid YAML ({msg})") from None
    if path[0] in COMMAND_LINE_KEYS:
        raise ValueError(f"--set {text!r}: {path[0]} is a command-line option (--{path[0]})")
    return path, value


def override_layer(path: Sequence[str], value: Any) -> dict[str, Any]:
    """The nested mapping ``{path[0]: {path[1]: ... value}}``."""
    out: Any = value
    for part in reversed(path):
        out = {part: out}
    return out


def read_settings_file(path: str | Path, what: str = "--hyperparams") -> dict[str, Any]:
    """The mapping of a hyperparameter file; ``ValueError`` for a missing, unreadable or
    non-mapping file or an unknown top-level key."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"{what}: file {str(p)!r} does not exist")
    try:
        data = yaml_load(p.read_text())
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{what} {str(p)!r}: cannot read it ({exc})") from None
    except yaml.YAMLError as exc:
        msg = str(exc).replace("\n", " ")
        raise ValueError(f"{what} {str(p)!r}: not valid YAML ({msg})") from None
    if data is None:
        return {}
    allowed = [k for k in RunSettings.keys() if k not in COMMAND_LINE_KEYS]
    data = as_mapping(f"{what} {str(p)!r}", data, [*allowed, "algo", "comment"])
    data.pop("comment", None)
    return data


#: ``--defaults``: every matching entry of the defaults table, or the algorithm's base alone.
DEFAULTS_CHOICES = ("tuned", "base")


@dataclass
class TrainArgs:
    """The ``relay-train`` command line. ``None`` means "not given": a new run takes the
    default (:data:`COMMAND_LINE_DEFAULTS`, or the settings' layers), a resumed run its saved
    value."""

    algo: str
    scenario: str | None = None
    agents: int | None = None
    stage_agents: list[int] | None = None
    """Several K of ``--agents`` (one policy across team sizes): ``hyperparams.stage_agents``."""
    steps: int | None = None
    """Training length in game steps (one step of one game, all K drones)."""
    seed: int | None = None
    out: Path = Path("runs/run")
    view: str | None = None
    critic: str | None = None
    action_type: str | None = None
    hyperparams: str | None = None
    overrides: list[str] = field(default_factory=list)
    defaults: str = "tuned"
    """Which entries of the defaults table a new run takes: ``"tuned"`` (every entry that
    matches) or ``"base"`` (the algorithm's base entry only: the first round's defaults)."""
    resume: bool = False
    progress_bar: bool = True
    argv: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Layer:
    """One layer of the settings: a partial mapping and where it came from."""

    source: str
    data: Mapping[str, Any]


def command_layers(args: TrainArgs) -> list[Layer]:
    """The layers the command line adds over the defaults: the file, the options, ``--set``
    (``ValueError`` for a bad file or override)."""
    layers = []
    if args.hyperparams:
        data = read_settings_file(args.hyperparams)
        file_algo = data.pop("algo", args.algo)
        if file_algo != args.algo:
            raise ValueError(
                f"--hyperparams {args.hyperparams!r} is for algo {file_algo!r}, not {args.algo!r}"
            )
        layers.append(Layer(f"--hyperparams {args.hyperparams}", data))
    options = {n: getattr(args, n) for n in ("view", "critic", "action_type")
               if getattr(args, n) is not None}  # fmt: skip
    if options:
        layers.append(Layer("command line", options))
    if args.stage_agents:
        ks = [int(k) for k in args.stage_agents]
        layers.append(Layer("--agents", {"hyperparams": {"stage_agents": ks}}))
    for text in args.overrides:
        path, value = parse_override(text)
        layers.append(Layer(f"--set {text}", override_layer(path, value)))
    return layers


def merge_layers(layers: Sequence[Layer]) -> tuple[dict[str, Any], dict[str, str]]:
    """The merged mapping of ``layers`` and, for each dotted leaf, the source that set it."""
    merged: dict[str, Any] = {}
    origin: dict[str, str] = {}
    for layer in layers:
        if not isinstance(layer.data, Mapping):
            raise ValueError(f"{layer.source}: expected a mapping, got {layer.data!r}")
        merged = _merge_checked(merged, layer.data, layer.source)
        for path in leaf_paths(layer.data):
            for old in [k for k in origin if k.startswith(path + ".") or
                        path.startswith(k + ".")]:  # fmt: skip
                del origin[old]
            origin[path] = layer.source
    return merged, origin


def _merge_checked(base: dict[str, Any], over: Mapping[str, Any], source: str) -> dict[str, Any]:
    try:
        return deep_merge(base, over)
    except (TypeError, AttributeError) as exc:  # pragma: no cover - keys that are not names
        raise ValueError(f"{source}: {exc}") from None


def settings_diff(a: RunSettings, b: RunSettings) -> list[tuple[str, Any, Any]]:
    """(dotted key, value in ``a``, value in ``b``) for every key whose values differ, at the
    deepest level where both are mappings (``aids.bonus (None -> {...})``)."""
    return _diff(a.to_dict(), b.to_dict(), "")


def _diff(a: Any, b: Any, prefix: str) -> list[tuple[str, Any, Any]]:
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        out = []
        for key in sorted(set(a) | set(b), key=str):
            out += _diff(a.get(key), b.get(key), f"{prefix}{key}.")
        return out
    return [] if a == b else [(prefix[:-1], a, b)]
