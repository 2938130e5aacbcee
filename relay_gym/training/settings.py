"""What a training run is: :class:`TrainArgs` (the command line) and its resolved settings.

A run's settings are one plain mapping (what ``RUN_DIR/config.yaml`` records)::

    algo, view, critic, scenario, agents, action_type, steps, seed   # from the command line
    n_games          games played in parallel (the slot view has n_games * K SB3 slots)
    observation      the drone's observation in the slot view: local | maddpg | global
    hyperparams      keyword arguments of the algorithm (e.g. SB3's PPO(...)); policy_kwargs too
    aids             {"bonus": {...} | null, "curriculum": {...} | null}  (training/aids.py)
    eval             {"every": game steps, "n_states": N, "seed": S}: periodic evaluation
    checkpoint_every game steps between checkpoints
    warm_start       null, or {"n_states", "epochs", ...}: SB3 PPO/A2C on the slot view start from
                     the baseline imitated (relay_gym.training.imitation; sb3_train.warm_start)

They are built from the algorithm's defaults (:data:`DEFAULTS`, any framework may add its own),
then the hyperparameter file (``--hyperparams FILE``, YAML with any of the keys above but the
command-line ones), then ``--set key=value`` overrides (dotted keys reach into mappings:
``--set hyperparams.learning_rate=1e-4 aids.bonus=null eval.every=20000``; values are read as
YAML, so ``1e-4``, ``[64, 64]``, ``null`` and ``true`` work).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from relay_gym.core.config import ACTION_TYPES, SCENARIOS

#: Seed of the held-out states of the periodic evaluation (not the evaluation sets' seed).
HELDOUT_SEED = 31_415
#: Keys a hyperparameter file may set.
FILE_KEYS = ("n_games", "observation", "hyperparams", "aids", "eval", "checkpoint_every",
             "action_type", "view", "critic", "warm_start")  # fmt: skip

COMMON_DEFAULTS: dict[str, Any] = {
    "n_games": 64,
    "observation": "local",
    "hyperparams": {},
    "aids": {"bonus": None, "curriculum": None},
    "eval": {"every": 50_000, "n_states": 200, "seed": HELDOUT_SEED},
    "checkpoint_every": 100_000,
    "warm_start": None,
}

#: SAC's and TD3's shared defaults (off-policy, continuous actions).
_OFF_POLICY_DEFAULTS: dict[str, Any] = {
    "action_type": "continuous",
    "n_games": 16,
    "hyperparams": {"learning_starts": 1000, "batch_size": 256, "train_freq": 1,
                    "gradient_steps": 1, "buffer_size": 300_000},
}  # fmt: skip

#: Per-algorithm defaults merged over COMMON_DEFAULTS (frameworks register theirs here too).
DEFAULTS: dict[str, dict[str, Any]] = {
    "ppo": {
        "action_type": "discrete",
        "hyperparams": {
            "n_steps": 64,
            "n_epochs": 4,
            "batch_size": 1024,
            "policy_kwargs": {"net_arch": [64, 64]},
        },
    },  # fmt: skip
    "a2c": {"action_type": "discrete", "hyperparams": {"n_steps": 8}},
    "sac": copy.deepcopy(_OFF_POLICY_DEFAULTS),
    "td3": copy.deepcopy(_OFF_POLICY_DEFAULTS),
}


@dataclass
class TrainArgs:
    """The ``relay-train`` command line (every framework's trainer receives it)."""

    algo: str
    scenario: str = "iso"
    agents: int = 3
    steps: int = 100_000
    """Training length in game steps (one step of one game, all K drones)."""
    seed: int = 0
    out: Path = Path("runs/run")
    view: str | None = None
    """slot | game (None: the file's or "slot")."""
    critic: str | None = None
    """local | global (None: the file's or "local")."""
    action_type: str | None = None
    """discrete | continuous (None: the file's or the algorithm's default)."""
    hyperparams: str | None = None
    overrides: list[str] = field(default_factory=list)
    resume: bool = False
    progress_bar: bool = True
    argv: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["out"] = str(self.out)
        return d


def deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` updated by ``over``, recursively for mappings (copies; inputs unchanged)."""
    out = copy.deepcopy(dict(base))
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b=value"`` -> (["a", "b"], value read as YAML); ``ValueError`` if malformed."""
    if "=" not in text or text.startswith("="):
        raise ValueError(f"--set: got {text!r}; expected key=value (e.g. hyperparams.gamma=0.99)")
    key, raw = text.split("=", 1)
    try:
        value = yaml.safe_load(raw) if raw != "" else ""
    except yaml.YAMLError as exc:
        raise ValueError(f"--set {text!r}: value is not valid YAML ({exc})") from None
    return key.split("."), value


def apply_override(settings: dict[str, Any], path: Sequence[str], value: Any) -> None:
    """Set ``settings[path[0]][path[1]]... = value`` (intermediate mappings are created)."""
    node = settings
    for part in path[:-1]:
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        if not isinstance(nxt, dict):
            raise ValueError(f"--set {'.'.join(path)}: {part!r} is {nxt!r}, not a mapping")
        node = nxt
    node[path[-1]] = value


def read_hyperparams(path: str | Path) -> dict[str, Any]:
    """The mapping in a hyperparameter file; ``ValueError`` for a missing file or bad keys."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"--hyperparams: file {str(p)!r} does not exist")
    try:
        data = yaml.safe_load(p.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"--hyperparams {str(p)!r}: not valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"--hyperparams {str(p)!r}: expected a mapping at the top")
    unknown = sorted(set(data) - set(FILE_KEYS) - {"algo", "comment"})
    if unknown:
        raise ValueError(
            f"--hyperparams {str(p)!r}: unknown keys {unknown}; allowed: {', '.join(FILE_KEYS)}"
        )
    return data


def resolve_settings(args: TrainArgs) -> dict[str, Any]:
    """The run's settings (module docstring) for ``args``; ``ValueError`` for bad values."""
    if args.algo not in DEFAULTS:
        raise ValueError(f"--algo: got {args.algo!r}; allowed: {', '.join(sorted(DEFAULTS))}")
    settings = deep_merge(COMMON_DEFAULTS, DEFAULTS[args.algo])
    settings.setdefault("view", "slot")
    settings.setdefault("critic", "local")
    if args.hyperparams:
        data = read_hyperparams(args.hyperparams)
        if data.get("algo", args.algo) != args.algo:
            raise ValueError(
                f"--hyperparams {args.hyperparams!r} is for algo {data['algo']!r}, "
                f"not {args.algo!r}"
            )
        data.pop("comment", None)
        data.pop("algo", None)
        settings = deep_merge(settings, data)
    for name in ("view", "critic", "action_type"):
        if getattr(args, name) is not None:
            settings[name] = getattr(args, name)
    for text in args.overrides:
        path, value = parse_override(text)
        if path[0] in ("algo", "scenario", "agents", "steps", "seed"):
            raise ValueError(f"--set {text!r}: {path[0]} is a command-line option (--{path[0]})")
        apply_override(settings, path, value)
    settings.update(
        algo=args.algo, scenario=args.scenario, agents=args.agents, steps=args.steps,
        seed=args.seed,
    )  # fmt: skip
    check_settings(settings)
    return settings


def _positive_int(settings: Mapping[str, Any], name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name}: got {value!r}; allowed: an integer >= 1")


def check_settings(s: Mapping[str, Any]) -> None:
    """``ValueError`` naming the first setting out of its allowed values."""
    if s["scenario"] not in SCENARIOS:
        raise ValueError(f"--scenario: got {s['scenario']!r}; allowed: {', '.join(SCENARIOS)}")
    _positive_int(s, "--agents", s["agents"])
    _positive_int(s, "--steps", s["steps"])
    if isinstance(s["seed"], bool) or not isinstance(s["seed"], int) or s["seed"] < 0:
        raise ValueError(f"--seed: got {s['seed']!r}; allowed: an integer >= 0")
    if s["view"] not in ("slot", "game"):
        raise ValueError(f"--view: got {s['view']!r}; allowed: slot, game")
    if s["critic"] not in ("local", "global"):
        raise ValueError(f"--critic: got {s['critic']!r}; allowed: local, global")
    if s["action_type"] not in ACTION_TYPES:
        raise ValueError(
            f"--action-type: got {s['action_type']!r}; allowed: {', '.join(ACTION_TYPES)}"
        )
    if s["observation"] not in ("local", "maddpg", "global"):
        raise ValueError(f"observation: got {s['observation']!r}; allowed: local, maddpg, global")
    _positive_int(s, "n_games", s["n_games"])
    _positive_int(s, "checkpoint_every", s["checkpoint_every"])
    ev = s["eval"]
    if not isinstance(ev, Mapping) or set(ev) - {"every", "n_states", "seed"}:
        raise ValueError(f"eval: got {ev!r}; allowed keys: every, n_states, seed")
    _positive_int(s, "eval.every", ev.get("every"))
    if not isinstance(ev.get("n_states"), int) or ev["n_states"] < 0:
        raise ValueError(f"eval.n_states: got {ev.get('n_states')!r}; allowed: an integer >= 0")
    if not isinstance(s["hyperparams"], Mapping):
        raise ValueError(f"hyperparams: got {s['hyperparams']!r}; expected a mapping")
    from relay_gym.training.aids import TrainingAids

    TrainingAids.from_dict(s["aids"])  # ValueError for bad aid values
