"""How far a cell of the grid got (:func:`progress`), every file of it checked (:func:`inspect`).

A cell's :func:`progress` is read from the files of its layout (:mod:`relay_gym.sweep.cells`)
alone (so a sweep started again, on any
machine that sees ``OUT``, knows what is left), and every file is checked, on every sweep, before
a cell counts as done (:func:`inspect`):

``finished``
    status.json says ``finished`` for the grid's steps (config.yaml's ``settings.steps``: fewer
    is ``resume``, relay-train continues the run to the longer ``--steps``; more is ``broken``),
    the final model (``final_model.zip``, ``.pt`` or ``.set.pt``;
    never a stand-in) is there, ``eval/run.json`` says the evaluation played that file (its
    sha256; with the entry's ``play: best``, the run's ``best_model.*``),
    ``eval/results.csv`` holds exactly the grid's states (idx 0 .. n_states - 1) for the
    cell's model and the baseline at every evaluated K and nothing else, and ``summary.csv``
    agrees (a row per (scenario, K, policy) with those n states).
``evaluate``
    training finished; the evaluation is missing, cut off, or its summary does not agree:
    relay-eval runs again in ``eval/`` (it keeps the rows it has and plays the missing ones).
``reevaluate``
    training finished; ``eval/`` is of something else (a stand-in model, another model file,
    other states or K): it is moved aside to ``<seed>.eval-aside-<n>`` and evaluated anew.
``resume``
    a run with a checkpoint.
``restart``
    a run folder relay-train would replace (a run without a checkpoint) or refuse (other
    files: then it is moved aside to ``<seed>.abandoned-<n>`` first).
``new``
    nothing yet.
``broken``
    a file the sweep will not guess about: a status.json that is not relay-train's, a finished
    run without its final model. The cell fails with one line naming the file
    (:attr:`CellState.reason`) until the file is restored or the run folder moved aside.
"""

from __future__ import annotations

import csv
import json
import re
from dataclasses import dataclass
from pathlib import Path

from relay_gym.models.formats import SUFFIXES, file_sha256
from relay_gym.models.run_folder import CHECKPOINTS, RUN_MODEL_STEMS
from relay_gym.sweep.cells import Cell

#: The relay-eval summary whose presence means the evaluation finished.
EVAL_SUMMARY = "summary.csv"
#: A finished relay-train checkpoint in a model format of :data:`SUFFIXES` (not a
#: ``step_<n>.partial.zip`` still being written).
CHECKPOINT = re.compile(r"^step_\d+(?:" + "|".join(re.escape(s) for s in SUFFIXES) + ")$")
#: What :func:`progress` returns.
PROGRESS = ("finished", "evaluate", "reevaluate", "resume", "restart", "new", "broken")
_FINAL, _BEST = RUN_MODEL_STEMS  # final_model, best_model
#: The final model of a finished relay-train run, one name per model format.
FINAL_MODELS = tuple(f"{_FINAL}{suffix}" for suffix in SUFFIXES)
#: The best model by the run's held-out evaluations (played with ``play: best``).
BEST_MODELS = tuple(f"{_BEST}{suffix}" for suffix in SUFFIXES)
#: relay-train's states in status.json (relay_gym.training.run.STATES).
TRAIN_STATES = ("running", "interrupted", "failed", "finished")
#: The baseline's label in the evaluation.
BASELINE = "baseline"


@dataclass(frozen=True)
class CellState:
    """How far a cell got (:data:`PROGRESS`) and, when a file is wrong, which and why."""

    state: str
    reason: str = ""


def _train_status(cell: Cell) -> tuple[dict, str]:
    """(status.json's mapping, what is wrong with it); ({}, "") when there is none."""
    path = cell.run_dir / "status.json"
    try:
        text = path.read_text()
    except FileNotFoundError:
        return {}, ""
    except (OSError, UnicodeDecodeError) as exc:
        return {}, f"{path} cannot be read ({exc})"
    try:
        data = json.loads(text)
    except ValueError:
        return {}, f"{path} is not relay-train's status (not JSON)"
    if not isinstance(data, dict) or data.get("state") not in TRAIN_STATES:
        return {}, (f"{path} is not relay-train's status (state "
                    f"{data.get('state') if isinstance(data, dict) else data!r})")  # fmt: skip
    return data, ""


def has_checkpoint(cell: Cell) -> bool:
    """True when the run folder holds a finished relay-train checkpoint
    (``checkpoints/step_<n>`` with a model suffix, :data:`CHECKPOINT`)."""
    ckpt = cell.run_dir / CHECKPOINTS
    return ckpt.is_dir() and any(CHECKPOINT.match(p.name) for p in ckpt.iterdir())


def final_model(cell: Cell) -> Path | None:
    """The run's final model file (:data:`FINAL_MODELS`), None when there is none."""
    return _first_file(cell.run_dir, FINAL_MODELS)


def played_model(cell: Cell) -> Path | None:
    """The model file the cell's evaluation plays: the final one, or with ``play: best`` the
    best one (:data:`BEST_MODELS`); None when there is none."""
    return final_model(cell) if cell.play == "final" else _first_file(cell.run_dir, BEST_MODELS)


def _first_file(folder: Path, names: tuple[str, ...]) -> Path | None:
    for name in names:
        if (folder / name).is_file():
            return folder / name
    return None


def expected_keys(cell: Cell) -> set[tuple[str, int, str, int]]:
    """The (scenario, K, policy, idx) the cell's evaluation must hold: the grid's first
    ``eval_n_states`` states at every evaluated K, for the cell's model and the baseline."""
    ks = cell.eval_agents or (cell.agents,)
    return {(cell.scenario, K, policy, i) for K in ks for policy in (cell.rel, BASELINE)
            for i in range(cell.eval_n_states)}  # fmt: skip


def _result_keys(path: Path) -> tuple[set, bool, str]:
    """(keys of the complete lines, whether the last line was cut off, a problem elsewhere)."""
    text = path.read_text(errors="replace")
    cut = bool(text) and not text.endswith("\n")
    lines = text.splitlines()
    if cut:
        lines = lines[:-1]
    keys = set()
    for n, line in enumerate(lines[1:], start=2):
        f = line.split(",")
        try:
            keys.add((f[2], int(f[1]), f[3], int(f[0])))
        except (IndexError, ValueError):
            return keys, cut, f"{path}, line {n}: not a results line"
        if len(f) != len(lines[0].split(",")):
            return keys, cut, f"{path}, line {n}: not a results line"
    return keys, cut, ""


def _summary_counts(path: Path) -> dict[tuple[str, int, str], int] | None:
    try:
        with open(path, newline="") as fh:
            return {(r["scenario"], int(r["K"]), r["policy"]): int(r["n"])
                    for r in csv.DictReader(fh)}  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError):
        return None


#: eval_state's answers by the files' signature (a sweep asks about every cell more than once;
#: a file that changes changes its signature).
_EVAL_STATES: dict[tuple, CellState] = {}


def _signature(cell: Cell, model: Path) -> tuple:
    """(path, mtime in ns, size) of each file :func:`eval_state` reads (None when missing)."""
    out = []
    for p in (model, cell.eval_dir / "run.json", cell.eval_dir / "results.csv",
              cell.eval_dir / EVAL_SUMMARY):  # fmt: skip
        try:
            st = p.stat()
        except OSError:
            out.append((str(p), None))
            continue
        out.append((str(p), st.st_mtime_ns, st.st_size))
    return (cell.rel, cell.eval_n_states, cell.eval_agents, cell.agents, *out)


def eval_state(cell: Cell, model: Path) -> CellState:
    """Whether the evaluation in ``eval/`` is the finished one of ``model`` (module docstring):
    ``finished``, ``evaluate`` or ``reevaluate`` with the reason."""
    key = _signature(cell, model)
    found = _EVAL_STATES.get(key)
    if found is None:
        found = _EVAL_STATES[key] = _eval_state(cell, model)
    return found


def _eval_state(cell: Cell, model: Path) -> CellState:
    ev = cell.eval_dir
    if not (ev / "run.json").is_file():
        if ev.is_dir() and any(ev.iterdir()) and (ev / "results.csv").exists():
            return CellState("reevaluate", f"{ev / 'results.csv'} has no run.json beside it")
        return CellState("evaluate")
    try:
        spec = json.loads((ev / "run.json").read_text()).get("policies", {}).get(cell.rel)
    except (OSError, ValueError, AttributeError):
        return CellState("reevaluate", f"{ev / 'run.json'} cannot be read")
    if spec is not None:
        played = Path(str(spec.get("path", ""))).name
        if played != model.name:
            return CellState("reevaluate", f"{ev} played {played}, not the {cell.play} model "
                             f"{model.name}")  # fmt: skip
        if spec.get("sha256") != file_sha256(model):
            return CellState("reevaluate", f"{ev} played another {model.name} (its sha256 "
                             "differs from the run's)")  # fmt: skip
    results = ev / "results.csv"
    if not results.is_file():
        return CellState("evaluate", f"{results} is missing")
    keys, cut, problem = _result_keys(results)
    if problem:
        return CellState("reevaluate", problem)
    want = expected_keys(cell)
    extra = keys - want
    if extra:
        return CellState("reevaluate", f"{results} holds {len(extra)} rows of other states, K "
                         "or policies than the grid's")  # fmt: skip
    if keys != want or cut:
        tail = " (its last line cut off)" if cut else ""
        return CellState("evaluate", f"{results} holds {len(keys)} of the {len(want)} rows of "
                         f"the grid's states{tail}")  # fmt: skip
    counts = _summary_counts(ev / EVAL_SUMMARY)
    n = cell.eval_n_states
    groups = {(s, K, p) for s, K, p, _ in want}
    if counts is None or set(counts) != groups or any(counts[g] != n for g in groups):
        return CellState("evaluate", f"{ev / EVAL_SUMMARY} is missing or does not agree with "
                         f"{results.name}")  # fmt: skip
    return CellState("finished")


def _trained_steps(cell: Cell) -> int | None:
    """The ``steps`` the run's config.yaml records (what relay-train was asked to train for;
    None when it cannot be read)."""
    import yaml

    try:
        steps = yaml.safe_load((cell.run_dir / "config.yaml").read_text())["settings"]["steps"]
    except (OSError, ValueError, yaml.YAMLError, KeyError, TypeError):
        return None
    return steps if isinstance(steps, int) and not isinstance(steps, bool) else None


def inspect(cell: Cell) -> CellState:
    """How far the cell got, every file checked (module docstring)."""
    status, problem = _train_status(cell)
    if problem:
        return CellState("broken", f"{problem}; restore it or move the run folder aside")
    if status.get("state") == "finished":
        asked = _trained_steps(cell)
        if asked is not None and asked < cell.steps:
            return CellState("resume", f"trained for {asked} game steps, the grid asks "
                             f"{cell.steps}: relay-train --resume continues it")  # fmt: skip
        if asked is not None and asked > cell.steps:
            return CellState("broken", f"{cell.run_dir} was trained for {asked} game steps, "
                             f"the grid asks {cell.steps}; give the grid its steps back or "
                             "move the run folder aside")  # fmt: skip
        model = final_model(cell)
        if model is None:
            return CellState("broken", f"{cell.run_dir / 'final_model.*'} is missing: "
                             "status.json says finished but the final model is gone; restore it "
                             "or move the run folder aside to train the cell again")  # fmt: skip
        played = played_model(cell)
        if played is None:
            return CellState("broken", f"{cell.run_dir / 'best_model.*'} is missing: the grid "
                             "plays the run's best model (play: best), which only a run with "
                             "held-out evaluations writes; give the entry play: final or train "
                             "the cell again with evaluations")  # fmt: skip
        return eval_state(cell, played)
    run = cell.run_dir
    if (run / "config.yaml").is_file() and has_checkpoint(cell):
        return CellState("resume")
    if run.is_dir() and any(run.iterdir()):
        return CellState("restart")
    return CellState("new")


def progress(cell: Cell) -> str:
    """How far the cell got (one of :data:`PROGRESS`; module docstring)."""
    return inspect(cell).state


def read_record(cell: Cell) -> dict:
    """The cell's record (``{}`` before its first command)."""
    try:
        return json.loads(cell.record_path.read_text())
    except (OSError, ValueError):
        return {}
