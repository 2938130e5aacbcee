"""Grid files of ``relay-sweep``: a YAML mapping read into a checked :class:`Grid`.

Keys (``algorithms``, ``scenarios``, ``agents``, ``seeds`` and ``steps`` are required)::

    out: runs/sweep              # the results tree (relative: to the current directory)
    algorithms: [mappo, ppo]     # relay-train --algo names, or mappings (below)
    scenarios: [iso]             # iso, iso-jam, dir, dir-jam
    agents: [1, 3, 5]            # K
    seeds: [0, 1, 2]
    steps: 1000000               # game steps per run, or {algorithm: steps}; steps: a number
                                 # or one per K, {1: 1000000, 3: 2000000} (grid_values)
    hyperparams: {ppo: ../ppo_slot_iso_K3.yaml}     # optional: algorithm -> file
    set: {ppo: [n_games=32, aids.bonus=null]}       # optional: algorithm -> --set overrides
    eval: {n_states: 10000, seed: 20250101}         # optional (these are the defaults)

An entry of ``algorithms`` is a relay-train ``--algo`` name, or a mapping with ``name`` (the
label in the tree and the report; default: ``algo``), ``algo`` and optional ``hyperparams``,
``set``, ``steps``, ``view``, ``critic``, ``action_type``, ``eval_agents``, ``play``,
``defaults``, ``warm_start``, ``scenarios`` and ``agents`` (the entry's own; ``agents`` may be
a mapping by scenario, ``{iso: [1, 3, 5, 7, 9], iso-jam: [1, 3, 5]}``): so one algorithm can
appear twice with different settings (``{name: ppo_game, algo: ppo, view: game}``).
``defaults: base`` and ``warm_start: planner`` (or ``baseline``) pass relay-train's
``--defaults base`` (the algorithm's base entry alone) and ``--warm-start planner`` (the recipe,
said in the command and in the report's labels). ``play: best`` has relay-eval play each run's
best model by its own held-out evaluations (``--run-model best``), not its final one.
``eval_agents`` (a list of K) has relay-eval play each cell's model at those K instead of the
cell's K alone, for a team-size-invariant model (``set-mappo``, its stage K in
``set: [hyperparams.stage_agents=[1,3,5]]``): the report gets a row per K played. The top-level
``steps``, ``hyperparams`` and ``set`` mappings are keyed by that name; an entry's own keys win.
Hyperparameter files are relative to the grid file. Anything else (an unknown key, a wrong
type, scenario or algorithm, a duplicate, a missing file) is a :class:`GridError` naming the key.
So are: a file that is not UTF-8 text, a key written twice in one mapping (YAML would keep the
last one silently), a name that is not path-safe (:data:`NAME_PATTERN`) or is one of
:data:`RESERVED_NAMES`, ``seeds`` given as one number (``seeds: 3`` would be seed 3 alone: write
``[3]``), and an empty ``eval``.

Size: :func:`check_size` refuses a grid of more than :data:`MAX_CELLS` cells unless forced
(``relay-sweep --force``), and warns above :data:`WARN_CELLS`.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from relay_gym.core.config import ACTION_TYPES
from relay_gym.core.scenarios import SCENARIO_NAMES as SCENARIOS
from relay_gym.evaluation.states import EVAL_BASE_SEED
from relay_gym.sweep.grid_values import (
    GridError,
    fail,
    int_list,
    positive,
    scenario_list,
    seeds,
    steps_value,
)
from relay_gym.sweep.strict_yaml import DuplicateKey, StrictLoader
from relay_gym.training.algorithms import algorithm_names
from relay_gym.training.setting_values import EXPERTS
from relay_gym.training.settings import DEFAULTS_CHOICES

#: relay-train's --algo names (the algorithm registry, which imports no training framework).
ALGORITHMS = tuple(algorithm_names())
#: Keys of a grid file.
GRID_KEYS = (
    "out",
    "algorithms",
    "scenarios",
    "agents",
    "seeds",
    "steps",
    "hyperparams",
    "set",
    "eval",
    "description",
    "cost",
)
REQUIRED_KEYS = ("algorithms", "scenarios", "agents", "seeds", "steps")
#: Keys of a mapping entry of ``algorithms``.
ALGORITHM_KEYS = ("name", "algo", "hyperparams", "set", "steps", "view", "critic", "action_type",
                  "eval_agents", "play", "defaults", "scenarios", "agents",
                  "warm_start")  # fmt: skip
PLAY_CHOICES = ("final", "best")  #: The models of a run an entry's ``play`` may name.
EVAL_KEYS = ("n_states", "seed")
#: ``eval`` when not given: the paper's 10,000 fixed states per K.
DEFAULT_EVAL = {"n_states": 10_000, "seed": EVAL_BASE_SEED}
DEFAULT_OUT = "runs/sweep"
#: What a name of ``algorithms`` may be: it is a folder of the results tree.
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")
#: Names a grid entry may not take: the report's folder and the sweep's own files in ``OUT``.
RESERVED_NAMES = ("report", "sweep.json", "relay-sweep.lock")
#: Cells above which a grid is refused unless forced (``--force``).
MAX_CELLS = 10_000
#: Cells above which a sweep warns about the grid's size.
WARN_CELLS = 1_000


@dataclass(frozen=True)
class Algorithm:
    """One algorithm of the grid: its label, relay-train's ``--algo`` and its options."""

    name: str
    algo: str
    steps: int
    """Game steps per run (with ``steps_per_k``: the largest of them)."""
    hyperparams: Path | None = None
    overrides: tuple[str, ...] = ()
    view: str | None = None
    critic: str | None = None
    action_type: str | None = None
    eval_agents: tuple[int, ...] = ()
    """K at which relay-eval plays the cells' models (empty: each cell's own K)."""
    defaults: str | None = None
    """relay-train's ``--defaults`` (None: not given, the tuned table)."""
    steps_per_k: tuple[tuple[int, int], ...] = ()
    """(K, game steps) when ``steps`` was given per K (empty: ``steps`` at every K)."""
    scenarios: tuple[str, ...] = ()
    """The entry's own scenarios (empty: the grid's)."""
    agents: tuple[int, ...] = ()
    """The entry's own K (empty: the grid's); with ``agents_by_scenario``, every K it names."""
    agents_by_scenario: tuple[tuple[str, tuple[int, ...]], ...] = ()
    """(scenario, K) pairs when the entry's ``agents`` was a mapping by scenario."""
    warm_start: str | None = None
    """relay-train's ``--warm-start`` expert (None: not given)."""
    play: str = "final"
    """Which model of each run relay-eval plays (:data:`PLAY_CHOICES`)."""

    def steps_at(self, K: int) -> int:
        """Game steps of the runs at K."""
        return dict(self.steps_per_k).get(K, self.steps)

    def steps_record(self) -> int | dict[str, int]:
        """``steps`` as sweep.json's plan keeps it: the number, or ``{"K": steps}``."""
        return {str(K): n for K, n in self.steps_per_k} if self.steps_per_k else self.steps


@dataclass(frozen=True)
class Grid:
    """A checked grid file (module docstring)."""

    path: Path
    out: Path
    algorithms: tuple[Algorithm, ...]
    scenarios: tuple[str, ...]
    agents: tuple[int, ...]
    seeds: tuple[int, ...]
    eval_n_states: int = DEFAULT_EVAL["n_states"]
    eval_seed: int = DEFAULT_EVAL["seed"]
    extra: dict[str, Any] = field(default_factory=dict)

    def scenarios_of(self, a: Algorithm) -> tuple[str, ...]:
        """The scenarios of ``a``'s cells: its own, else the grid's."""
        return a.scenarios or self.scenarios

    def agents_of(self, a: Algorithm, scenario: str | None = None) -> tuple[int, ...]:
        """The K of ``a``'s cells in ``scenario`` (None: in any of its scenarios): its own,
        else the grid's."""
        if scenario is not None and a.agents_by_scenario:
            return dict(a.agents_by_scenario)[scenario]
        return a.agents or self.agents

    @property
    def n_cells(self) -> int:
        """Runs in the grid: per algorithm and scenario, its K x seeds."""
        return sum(len(self.agents_of(a, s)) for a in self.algorithms
                   for s in self.scenarios_of(a)) * len(self.seeds)  # fmt: skip


def _per_algorithm(path: Path, data: Mapping, key: str, names: list[str]) -> dict[str, Any]:
    value = data.get(key)
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise fail(path, key, f"got {value!r}; must be a mapping from algorithm to a value")
    unknown = [k for k in value if k not in names]
    if unknown:
        raise fail(path, key, f"names {unknown}, not in algorithms ({', '.join(names)})")
    return dict(value)


def _overrides(path: Path, key: str, value: Any) -> tuple[str, ...]:
    if value is None:
        return ()
    if isinstance(value, Mapping):  # {hyperparams.gamma: 0.99} -> "hyperparams.gamma=0.99"
        return tuple(f"{k}={_yaml_value(v)}" for k, v in value.items())
    items = value if isinstance(value, list) else [value]
    for v in items:
        if not isinstance(v, str) or "=" not in v or v.startswith("="):
            raise fail(path, key, f"got {v!r}; an override is 'key=value' (relay-train --set)")
    return tuple(items)


def _yaml_value(value: Any) -> str:
    """``value`` as one line of YAML (what relay-train's ``--set key=value`` reads back)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=1_000_000)
    return text.removesuffix("\n...\n").strip()


def _hyperparams(path: Path, key: str, value: Any) -> Path | None:
    if value is None:
        return None
    if not isinstance(value, str):
        raise fail(path, key, f"got {value!r}; must be the path of a YAML file")
    file = Path(value) if os.path.isabs(value) else (path.parent / value)
    if not file.is_file():
        raise fail(path, key, f"file {value!r} not found (paths are relative to the grid file)")
    return file.resolve()


def _choice(path: Path, key: str, value: Any, allowed: tuple[str, ...]) -> str | None:
    if value is not None and value not in allowed:
        raise fail(path, key, f"got {value!r}; allowed: {', '.join(allowed)}")
    return value


def _algorithms(path: Path, data: Mapping, agents: tuple[int, ...], scenarios: tuple[str, ...]
                ) -> tuple[Algorithm, ...]:  # fmt: skip
    entries = data["algorithms"]
    if not isinstance(entries, list) or not entries:
        raise fail(path, "algorithms", "must be a non-empty list")
    raw: list[dict[str, Any]] = []
    for i, entry in enumerate(entries):
        where = f"algorithms[{i}]"
        if isinstance(entry, str):
            entry = {"algo": entry}
        if not isinstance(entry, Mapping):
            raise fail(path, where, f"got {entry!r}; an algorithm name or a mapping")
        unknown = [k for k in entry if k not in ALGORITHM_KEYS]
        if unknown:
            raise fail(path, where, f"unknown keys {unknown}; allowed: {', '.join(ALGORITHM_KEYS)}")
        algo = entry.get("algo")
        if algo not in ALGORITHMS:
            raise fail(path, where, f"algo {algo!r}; allowed: {', '.join(ALGORITHMS)}")
        name = entry.get("name", algo)
        if not isinstance(name, str) or not NAME_PATTERN.match(name):
            raise fail(
                path,
                where,
                f"name {name!r}; a folder name of letters, digits and _ . + - "
                "that starts with a letter or digit",
            )
        if name.lower() in RESERVED_NAMES:
            raise fail(path, where, f"name {name!r} is reserved (the tree's "
                        f"{', '.join(RESERVED_NAMES)}); choose another")  # fmt: skip
        raw.append({**entry, "name": name})
    names = [e["name"] for e in raw]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise fail(path, "algorithms", f"{dup} appear twice; give each entry its own name")
    steps_top = data["steps"]
    steps_map = _per_algorithm(path, data, "steps", names) if isinstance(steps_top, Mapping) else {}
    hyper_map = _per_algorithm(path, data, "hyperparams", names)
    set_map = _per_algorithm(path, data, "set", names)
    out = []
    for e in raw:
        n = e["name"]
        w, ks = f"algorithms[{n}]", e.get("eval_agents")
        if "steps" in e:
            key, value = f"algorithms[{n}].steps", e["steps"]
        elif isinstance(steps_top, Mapping):
            if n not in steps_map:
                raise fail(path, "steps", f"no entry for {n!r} (steps is a mapping)")
            key, value = f"steps.{n}", steps_map[n]
        else:
            key, value = "steps", steps_top
        own_scenarios = () if e.get("scenarios") is None else scenario_list(
            path, f"{w}.scenarios", e["scenarios"], SCENARIOS)  # fmt: skip
        by_scenario = _agents_by_scenario(path, f"{w}.agents", e.get("agents"),
                                          own_scenarios or scenarios)  # fmt: skip
        if by_scenario:
            own_agents = tuple(dict.fromkeys(K for _, ks in by_scenario for K in ks))
        else:
            own_agents = () if e.get("agents") is None else int_list(
                path, f"{w}.agents", e["agents"], 1)  # fmt: skip
        steps, per_k = steps_value(path, key, value, own_agents or agents)
        out.append(
            Algorithm(
                name=n,
                algo=e["algo"],
                steps=steps,
                steps_per_k=per_k,
                hyperparams=_hyperparams(
                    path, f"hyperparams.{n}", e.get("hyperparams", hyper_map.get(n))
                ),
                overrides=(
                    *_overrides(path, f"set.{n}", set_map.get(n)),
                    *_overrides(path, f"algorithms[{n}].set", e.get("set")),
                ),
                view=_choice(path, f"{w}.view", e.get("view"), ("slot", "game")),
                critic=_choice(path, f"{w}.critic", e.get("critic"), ("local", "global")),
                action_type=_choice(path, f"{w}.action_type", e.get("action_type"), ACTION_TYPES),
                eval_agents=() if ks is None else int_list(path, f"{w}.eval_agents", ks, 1),
                defaults=_choice(path, f"{w}.defaults", e.get("defaults"), DEFAULTS_CHOICES),
                warm_start=_choice(path, f"{w}.warm_start", e.get("warm_start"), EXPERTS),
                scenarios=own_scenarios,
                agents=own_agents,
                agents_by_scenario=by_scenario,
                play=_choice(path, f"{w}.play", e.get("play"), PLAY_CHOICES) or "final",
            )
        )
    return tuple(out)


def _agents_by_scenario(path: Path, key: str, value: Any, scenarios: tuple[str, ...]
                        ) -> tuple[tuple[str, tuple[int, ...]], ...]:  # fmt: skip
    """An entry's ``agents`` given per scenario (``{iso: [1, 3, 5, 7, 9], iso-jam: [1, 3, 5]}``):
    one key for each of the entry's scenarios; () when ``agents`` is not a mapping."""
    if not isinstance(value, Mapping):
        return ()
    if set(value) != set(scenarios):
        raise fail(path, key, f"a mapping by scenario names each of the entry's scenarios "
                   f"({', '.join(scenarios)}) once; got {', '.join(map(str, value))}")  # fmt: skip
    return tuple((s, int_list(path, f"{key}.{s}", value[s], 1)) for s in scenarios)


def parse_grid(data: Any, path: str | os.PathLike = "<grid>") -> Grid:
    """A :class:`Grid` from the mapping of a grid file (``path`` names it in errors and anchors
    its relative hyperparameter files); :class:`GridError` for anything that cannot be run."""
    path = Path(path)
    if not isinstance(data, Mapping):
        raise GridError(
            f"grid {str(path)!r}: must be a YAML mapping with the keys {', '.join(REQUIRED_KEYS)}"
        )
    unknown = [k for k in data if k not in GRID_KEYS]
    if unknown:
        raise fail(path, "top level", f"unknown keys {unknown}; allowed: {', '.join(GRID_KEYS)}")
    missing = [k for k in REQUIRED_KEYS if k not in data]
    if missing:
        raise fail(path, "top level", f"missing keys {missing}")
    scenarios = scenario_list(path, "scenarios", data["scenarios"], SCENARIOS)
    ev = data.get("eval", {})
    if "eval" in data and (not isinstance(ev, Mapping) or not ev):
        raise fail(path, "eval", f"got {ev!r}; a mapping with any of the keys "
                    f"{', '.join(EVAL_KEYS)} (leave eval out for the defaults)")  # fmt: skip
    if not isinstance(ev, Mapping) or any(k not in EVAL_KEYS for k in ev):
        raise fail(path, "eval", f"got {ev!r}; a mapping with the keys {', '.join(EVAL_KEYS)}")
    ev = {**DEFAULT_EVAL, **ev}
    n_states = positive(path, "eval.n_states", ev["n_states"])
    seed = ev["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail(path, "eval.seed", f"got {seed!r}; must be an integer >= 0")
    out = data.get("out", DEFAULT_OUT)
    if not isinstance(out, str) or not out:
        raise fail(path, "out", f"got {out!r}; must be a folder path")
    agents = int_list(path, "agents", data["agents"], 1)
    return Grid(
        path=path,
        out=Path(out),
        algorithms=_algorithms(path, data, agents, scenarios),
        scenarios=scenarios,
        agents=agents,
        seeds=seeds(path, data["seeds"]),
        eval_n_states=n_states,
        eval_seed=seed,
        extra={k: data[k] for k in ("description", "cost") if k in data},
    )


def load_grid(path: str | os.PathLike) -> Grid:
    """Read and check the grid file ``path`` (:class:`GridError` on any problem, also for a
    file that is not UTF-8 and for a key written twice)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise GridError(f"grid {str(path)!r}: cannot be read ({exc.strerror or exc})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GridError(f"grid {str(path)!r}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at "
                        f"offset {exc.start}); save it as UTF-8") from None  # fmt: skip
    try:
        data = yaml.load(text, Loader=StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except DuplicateKey as exc:
        raise GridError(f"grid {str(path)!r}: {exc}") from None
    except yaml.YAMLError as exc:
        msg = str(exc).replace("\n", " ")
        raise GridError(f"grid {str(path)!r}: not valid YAML ({msg})") from None
    return parse_grid(data, path)


def check_size(grid: Grid, force: bool = False) -> str | None:
    """``GridError`` for a grid of more than :data:`MAX_CELLS` cells unless ``force``; a warning
    (one line) above :data:`WARN_CELLS` cells, else None."""
    n = grid.n_cells
    if n > MAX_CELLS and not force:
        raise GridError(f"grid {str(grid.path)!r}: {n:,} cells, more than the cap of "
                        f"{MAX_CELLS:,}; split the grid, or give --force to run it "
                        "anyway")  # fmt: skip
    if n > WARN_CELLS:
        return (f"grid {str(grid.path)!r} has {n:,} cells (more than {WARN_CELLS:,}): a large "
                "tree and a long sweep")  # fmt: skip
    return None
