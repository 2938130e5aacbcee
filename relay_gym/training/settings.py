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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import yaml

from relay_gym.core.config import ACTION_TYPES
from relay_gym.core.scenarios import SCENARIO_NAMES
from relay_gym.models.envelope import recipe_label
from relay_gym.training.aids import TrainingAids
from relay_gym.training.setting_values import (  # noqa: F401 - also importable from here
    DEVICE_PATTERN,
    EvalSettings,
    WarmStartSettings,
    aids_from_dict,
    as_choice,
    as_float,
    as_int,
    as_mapping,
    check_device_name,
    dotted,
    field_names,
    positive_float,
    resolve_device,
    yaml_load,
)

#: Settings given by command-line options only (not by a file or --set).
COMMAND_LINE_KEYS = ("algo", "scenario", "agents", "steps", "seed")
VIEWS = ("slot", "game")
CRITICS = ("local", "global")
OBSERVATIONS = ("local", "maddpg", "global", "set")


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
    error_name: str | None = None,
) -> Any:
    """A field of :class:`RunSettings`: its default, ``doc`` (the settings reference's text),
    ``read(name, value, where) -> value`` (checks and converts; ``ValueError``), ``write(value)
    -> plain value`` (config.yaml), the command-line ``option`` that sets it, ``allowed`` (the
    reference's "allowed" column) and ``error_name``, the name errors give it (default: the
    option; "" or no option: the dotted key)."""
    meta = {"doc": doc, "read": read, "write": write, "option": option, "allowed": allowed,
            "error_name": option if error_name is None else error_name}  # fmt: skip
    if default_factory is not dataclasses.MISSING:
        return field(default_factory=default_factory, metadata=meta)
    return field(default=default, metadata=meta)


def _int_at_least(minimum: int) -> Any:
    return lambda name, value, where: as_int(name, value, minimum)


def _one_of(allowed: Sequence[str]) -> Any:
    return lambda name, value, where: as_choice(name, value, allowed)


def int_setting(default: int, doc: str, minimum: int, option: str | None = None) -> Any:
    """A :func:`setting` holding an integer >= ``minimum``."""
    return setting(default, doc, read=_int_at_least(minimum), option=option,
                   allowed=f"an integer >= {minimum}")  # fmt: skip


def choice_setting(
    default: str, doc: str, choices: Sequence[str], option: str | None = None
) -> Any:
    """A :func:`setting` holding one of ``choices``."""
    return setting(default, doc, read=_one_of(choices), option=option,
                   allowed=", ".join(choices))  # fmt: skip


def _read_positive(name: str, value: Any, where: str) -> float:
    return positive_float(name, value)


def _read_device(name: str, value: Any, where: str) -> str:
    return check_device_name(name, value)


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
    scenario: str = choice_setting("iso", "the scenario (--scenario)", SCENARIO_NAMES, "--scenario")
    agents: int = int_setting(3, "the drones K (--agents)", 1, "--agents")
    steps: int = int_setting(100_000, "training length in game steps (--steps)", 1, "--steps")
    seed: int = int_setting(0, "the seed (--seed)", 0, "--seed")
    view: str = choice_setting(
        "slot",
        "slot: one policy shared by the drones; game: one centralized "
        "policy on the global state (SB3; BenchMARL runs are slot)",
        VIEWS,
        "--view",
    )
    critic: str = choice_setting(
        "local",
        "global: the value network sees the global state (SB3 PPO / A2C on the slot view)",
        CRITICS,
        "--critic",
    )
    action_type: str = choice_setting("discrete", "the drones' actions", ACTION_TYPES,
                                      "--action-type")  # fmt: skip
    observation: str = choice_setting("local", "the drone's observation", OBSERVATIONS)
    n_games: int = int_setting(64, "games played in parallel", 1)
    horizon_factor: float = setting(
        1.0,
        "C_time of the training game's T_max (evaluation uses 1.5)",
        read=_read_positive,
        allowed="a number > 0",
    )
    checkpoint_every: int = int_setting(100_000, "game steps between checkpoints", 1)
    threads: int = int_setting(
        1,
        "torch threads of the trainer (the small networks of the "
        "defaults gain from 2 only on cores that nothing else uses)",
        1,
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
        read=_read_warm_start, write=_write_part, option="--warm-start", error_name="",
        allowed="null or a mapping")  # fmt: skip

    # ---------------------------------------------------------------- conversions
    @classmethod
    def keys(cls) -> tuple[str, ...]:
        """The top-level keys of a settings mapping."""
        return field_names(cls)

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
            name = f.metadata["error_name"] or dotted(p, f.name)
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
    def recipe(self) -> str:
        """``"from scratch"`` or ``"warm start from planner"``
        (:func:`relay_gym.models.envelope.recipe_label`)."""
        return recipe_label(self.warm_start)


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


#: Defaults of the command-line options of a new run (the fields' defaults).
COMMAND_LINE_DEFAULTS: dict[str, Any] = {
    f.name: f.default for f in dataclasses.fields(RunSettings) if f.name in COMMAND_LINE_KEYS[1:]
}
#: ``--defaults``: every matching entry of the defaults table, or the algorithm's base alone.
DEFAULTS_CHOICES = ("tuned", "base")

if __name__ == "__main__":  # the docs' settings table: python -m relay_gym.training.settings
    print(settings_reference_markdown(), end="")
