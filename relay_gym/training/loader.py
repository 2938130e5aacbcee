"""The one loader of a new run's settings: the defaults table (with ``--warm-start``, its
``warm_start`` section too), then ``--hyperparams``, the options, ``--set`` and the
``--warm-start`` expert (the layers of :mod:`relay_gym.training.settings`), into a
:class:`~relay_gym.training.settings.RunSettings`."""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from relay_gym.core.scenarios import SCENARIO_NAMES
from relay_gym.training.algorithms import algorithm_record, warm_start_algorithms
from relay_gym.training.frameworks import algorithm_names, table_defaults
from relay_gym.training.setting_values import EXPERTS, Layer
from relay_gym.training.settings import (
    COMMAND_LINE_DEFAULTS,
    COMMAND_LINE_KEYS,
    DEFAULTS_CHOICES,
    RunSettings,
    as_choice,
    as_int,
    as_mapping,
    resolve_device,
    yaml_load,
)

#: Settings that relay-train's options set directly (``--view``, ``--critic``, ...).
OPTION_KEYS = ("view", "critic", "action_type", "device")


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
    warm_start: str | None = None
    """``--warm-start``: the expert a new model first imitates (planner | baseline), with the
    defaults table's ``warm_start`` section; None: from scratch."""
    device: str | None = None
    """``--device``: auto | cpu | cuda | cuda:N (None: the settings' layers, else auto)."""
    defaults: str = "tuned"
    """Which entries of the defaults table a new run takes: ``"tuned"`` (every entry that
    matches) or ``"base"`` (the algorithm's base entry only: the first round's defaults)."""
    resume: bool = False
    progress_bar: bool = True
    argv: list[str] = field(default_factory=list)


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
    options = {n: getattr(args, n) for n in OPTION_KEYS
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
        merged = _merge_checked(merged, _one_window_per_aid(layer.data), layer.source)
        for path in leaf_paths(layer.data):
            for old in [k for k in origin if k.startswith(path + ".") or
                        path.startswith(k + ".")]:  # fmt: skip
                del origin[old]
            origin[path] = layer.source
    return merged, origin


def _one_window_per_aid(data: Mapping[str, Any]) -> Mapping[str, Any]:
    """``data`` where an aid that names its window (``share`` or ``episodes``) clears the
    other: an aid's window is one choice, so a later layer's ``share`` replaces an earlier
    layer's ``episodes`` rather than adding to it."""
    aids = data.get("aids")
    if not isinstance(aids, Mapping):
        return data
    fixed = dict(aids)
    for name, aid in aids.items():
        if isinstance(aid, Mapping):
            given = [k for k in ("share", "episodes") if aid.get(k) is not None]
            if len(given) == 1:
                other = "episodes" if given[0] == "share" else "share"
                fixed[name] = {**aid, other: None}
    return {**data, "aids": fixed}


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


# ------------------------------------------------------------------------------ the loader
def load_settings(args: TrainArgs) -> tuple[RunSettings, dict[str, Any]]:
    """The settings of a new run for ``args`` and where they came from (``sources``: the
    defaults-table entries used and, per dotted key, the layer that set it).

    ``device`` comes out resolved (``"cpu"`` or ``"cuda:N"``, :func:`resolve_device`).
    ``ValueError`` (one line, naming the key) for an unknown algorithm, key or value, a
    ``--warm-start`` the algorithm does not take or that a file or ``--set`` contradicts. The
    algorithm's ``hyperparams`` are checked later by its record and its framework
    (:func:`relay_gym.training.frameworks.check_settings`).
    """
    if args.algo not in algorithm_names():
        raise ValueError(f"--algo: got {args.algo!r}; allowed: {', '.join(algorithm_names())}")
    given = {k: getattr(args, k) for k in COMMAND_LINE_KEYS[1:]}
    cli = {k: (COMMAND_LINE_DEFAULTS[k] if v is None else v) for k, v in given.items()}
    # the table is keyed by scenario and K: check those before looking them up
    as_choice("--scenario", cli["scenario"], SCENARIO_NAMES)
    as_int("--agents", cli["agents"], 1)
    if args.defaults not in DEFAULTS_CHOICES:
        raise ValueError(f"--defaults: got {args.defaults!r}; allowed: "
                         f"{', '.join(DEFAULTS_CHOICES)}")  # fmt: skip
    check_warm_start_option(args.algo, args.warm_start)
    table_layers = table_defaults(args.algo, cli["scenario"], cli["agents"],
                                  base_only=args.defaults == "base",
                                  warm_start=args.warm_start is not None)  # fmt: skip
    own = command_layers(args)
    layers = [*table_layers, *own, *warm_start_layers(args.warm_start, own)]
    merged, origin = merge_layers(layers)
    merged.update(algo=args.algo, **cli)
    settings = RunSettings.from_dict(merged)
    settings = settings.replace(device=resolve_device(settings.device))
    sources = {"defaults": [layer.source for layer in table_layers], "set_by": origin}
    return settings, sources


def check_warm_start_option(algo: str, expert: str | None) -> None:
    """``ValueError`` for a ``--warm-start`` that is no expert or that ``algo`` does not take."""
    if expert is None:
        return
    as_choice("--warm-start", expert, EXPERTS)
    if not algorithm_record(algo).warm_start:
        raise ValueError(f"--warm-start: {algo} takes no warm start; allowed for: "
                         f"{', '.join(warm_start_algorithms())}")  # fmt: skip


def warm_start_layers(expert: str | None, own: Sequence[Layer]) -> list[Layer]:
    """The layer of ``--warm-start EXPERT`` (none without it), after checking the command's own
    layers ``own`` (file, options, ``--set``) against it: with the option, a layer that sets
    ``warm_start`` to null or names another expert is a ``ValueError``."""
    if expert is None:
        return []
    for layer in own:
        if "warm_start" not in layer.data:
            continue
        value = layer.data["warm_start"]
        if value is None or value is False:
            raise ValueError(f"--warm-start {expert}: {layer.source} sets warm_start to null "
                             "(from scratch); drop one of the two")  # fmt: skip
        other = value.get("expert") if isinstance(value, Mapping) else None
        if other is not None and other != expert:
            raise ValueError(f"--warm-start {expert}: {layer.source} names the expert "
                             f"{other!r}; drop one of the two")  # fmt: skip
    return [Layer(f"--warm-start {expert}", {"warm_start": {"expert": expert}})]


def resolve_settings(args: TrainArgs) -> RunSettings:
    """:func:`load_settings` without the sources."""
    return load_settings(args)[0]


def recipe_record(settings: RunSettings, sources: Mapping[str, Any]) -> dict[str, Any]:
    """config.yaml's ``recipe``: how the model is trained, in words (``label``: from scratch,
    or warm start from which expert), the warm start's settings (null from scratch) and the
    fine-tune settings the defaults table's ``warm_start`` section set (dotted key -> value)."""
    flat = _flat(settings.to_dict())
    set_by = sources.get("set_by") or {}
    fine_tune = {key: flat.get(key) for key, source in sorted(set_by.items())
                 if ".warm_start." in source and not key.startswith("warm_start")}  # fmt: skip
    ws = settings.to_dict()["warm_start"]
    return {"label": settings.recipe, "warm_start": ws, "fine_tune": fine_tune}


def _flat(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, Mapping) and value:
            out.update(_flat(value, f"{prefix}{key}."))
        out[f"{prefix}{key}"] = copy.deepcopy(value)
    return out
