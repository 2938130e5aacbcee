"""Results in the formats of the field's tools: marl-eval's JSON and rliable's score arrays.

The command ``relay-eval export SOURCE [SOURCE ...] --out DIR [--plots]`` is
:mod:`relay_gym.evaluation.interop_cli`, the figures :mod:`relay_gym.evaluation.interop_plots`;
sources and files are described on docs/howto/interop.md. A SOURCE is a relay-sweep tree
(``OUT/<name>/<scenario>/<K>/<seed>/eval/results.csv``: the learner is the grid's name, the run
its seed, a task per scenario and K played) or a relay-eval run folder or its ``results.csv``
(every policy but the baseline is a learner, the i-th SOURCE is run i). Every played (learner,
run, scenario, K) becomes one :class:`RunScores`, paired with the baseline on the same states of
the same file. Written to ``--out``:

* ``marl_eval.json``: ``{"relay_gym": {task: {learner: {"run_<i>": {"step_0": {...},
  "absolute_metrics": {...}}}}}}``, marl-eval's raw-data layout: per metric the list of
  per-episode values (one per state), ``value`` (V), ``success`` (1 or 0) and
  ``value_over_baseline`` (a state's V over the baseline's mean V on the same states);
  ``step_count`` the game steps of the run folder's ``status.json``, else 0; tasks
  ``<scenario>_k<K>`` (``iso_k3``: marl-eval lower-cases every name).
* ``scores.npz``: rliable's inputs, one ``(runs, tasks)`` array per metric (``V_ratio``: mean V /
  baseline mean V; ``success``) and learner under ``"<metric>:<learner>"``, with ``tasks`` and
  ``learners``; the tasks every learner played, a learner's runs those present in all of them.
  :func:`load_scores` reads it back as ``{metric: {learner: array}}``.
* with ``--plots`` (the ``rliable`` extra): rliable's figures
  (:func:`relay_gym.evaluation.interop_plots.plot_rliable`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from relay_gym.core.config import SCENARIOS
from relay_gym.evaluation.results import RESULTS_NAME, played_agents, policy_rows, read_results
from relay_gym.models.run_folder import read_status

ENVIRONMENT = "relay_gym"
BASELINE = "baseline"
#: The per-episode metrics of marl-eval's JSON.
EPISODE_METRICS = ("value", "success", "value_over_baseline")
#: The metrics of the score arrays, each one number per (run, task).
SCORE_METRICS = ("V_ratio", "success")
JSON_NAME = "marl_eval.json"
NPZ_NAME = "scores.npz"


@dataclass(frozen=True)
class RunScores:
    """One run of one learner on one task: its per-state results and the baseline's on the same
    states (``idx`` sorted; ``V`` and ``V_base`` in the game's value units)."""

    learner: str
    run: str
    scenario: str
    K: int
    idx: np.ndarray
    V: np.ndarray
    success: np.ndarray
    V_base: np.ndarray
    game_steps: int = 0

    @property
    def task(self) -> str:
        return task_name(self.scenario, self.K)

    @property
    def V_ratio(self) -> float:
        """Mean V over the states divided by the baseline's mean V on them."""
        return float(self.V.mean() / self.V_base.mean())

    @property
    def success_rate(self) -> float:
        return float(self.success.mean())


def task_name(scenario: str, K: int) -> str:
    """marl-eval's task name of (scenario, K): ``iso_K3`` as ``iso_k3`` (it lower-cases)."""
    return f"{scenario}_k{K}"


def _task_order(task: str) -> tuple[int, int]:
    scenario, k = task.rsplit("_k", 1)
    return list(SCENARIOS).index(scenario), int(k)


def _pair(
    table: dict, scenario: str, K: int, policy: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(idx, V, success, V_base) of ``policy`` on the states the baseline also played."""
    mine, base = policy_rows(table, scenario, K, policy), policy_rows(table, scenario, K, BASELINE)
    idx = np.array(sorted(set(mine) & set(base)), dtype=np.int64)
    if idx.size == 0:
        return None
    return (
        idx,
        np.array([mine[i][1] for i in idx]),
        np.array([mine[i][2] for i in idx], dtype=float),
        np.array([base[i][1] for i in idx]),
    )


def status_game_steps(run_dir: str | os.PathLike) -> int:
    """The game steps a run folder's ``status.json`` records, else 0."""
    steps = read_status(run_dir).get("game_steps")
    return int(steps) if isinstance(steps, int) else 0


def _results_path(source: Path) -> Path:
    path = source / RESULTS_NAME if source.is_dir() else source
    if not path.is_file():
        raise ValueError(f"interop: {source}: no {RESULTS_NAME} (nor a relay-sweep tree)")
    return path


def runs_from_results(paths: Sequence[str | os.PathLike]) -> list[RunScores]:
    """The runs of relay-eval results (run folders or ``results.csv`` files): every policy but
    the baseline is a learner, the i-th path is run ``i``."""
    out = []
    for i, source in enumerate(paths):
        table = read_results(_results_path(Path(source)))
        keys = sorted(
            {
                (str(s), int(k), str(p))
                for s, k, p in zip(table["scenario"], table["K"], table["policy"], strict=True)
            }
        )
        for scenario, K, policy in keys:
            paired = None if policy == BASELINE else _pair(table, scenario, K, policy)
            if paired is not None:
                out.append(RunScores(policy, str(i), scenario, K, *paired))
    return out


def _int_dirs(folder: Path) -> list[tuple[int, Path]]:
    return sorted((int(p.name), p) for p in folder.iterdir() if p.is_dir() and p.name.isdigit())


def is_sweep_tree(path: str | os.PathLike) -> bool:
    """Whether ``path`` holds at least one ``<name>/<scenario>/<K>/<seed>/eval/results.csv``."""
    return Path(path).is_dir() and any(Path(path).glob(f"*/*/*/*/eval/{RESULTS_NAME}"))


def runs_from_sweep(tree: str | os.PathLike) -> list[RunScores]:
    """The runs of a relay-sweep tree: learner = the grid's name, run = the seed, one task per
    (scenario, K played); cells without an evaluation are skipped. A cell played at a K other
    than its own is the learner ``"<name> (trained at K=<K>)"``, so cells of one name trained
    at different K stay apart, as in the report."""
    out = []
    for name_dir in sorted(p for p in Path(tree).iterdir() if p.is_dir() and p.name != "report"):
        for scenario in SCENARIOS:
            if not (name_dir / scenario).is_dir():
                continue
            for cell_K, k_dir in _int_dirs(name_dir / scenario):
                for seed, run_dir in _int_dirs(k_dir):
                    path = run_dir / "eval" / RESULTS_NAME
                    if not path.is_file():
                        continue
                    table = read_results(path)
                    label = f"{name_dir.name}/{scenario}/{cell_K}/{seed}"
                    for K in played_agents(table, scenario, label):
                        paired = _pair(table, scenario, K, label)
                        if paired is not None:
                            learner = (name_dir.name if K == cell_K else
                                       f"{name_dir.name} (trained at K={cell_K})")  # fmt: skip
                            out.append(
                                RunScores(
                                    learner,
                                    str(seed),
                                    scenario,
                                    K,
                                    *paired,
                                    game_steps=status_game_steps(run_dir),
                                )
                            )
    return out


def load_runs(sources: Sequence[str | os.PathLike]) -> list[RunScores]:
    """The runs of ``sources``: one relay-sweep tree, or relay-eval results (run i = source i).

    Raises ``ValueError`` for a mix of the two, a source without results, or no paired run."""
    if not sources:
        raise ValueError("interop: no source given")
    trees = [is_sweep_tree(s) for s in sources]
    if any(trees):
        if len(sources) > 1:
            raise ValueError("interop: give one relay-sweep tree alone (its seeds are the runs)")
        runs = runs_from_sweep(sources[0])
    else:
        runs = runs_from_results(sources)
    if not runs:
        raise ValueError("interop: no learner played with the baseline on the same states")
    return runs


def to_marl_eval(runs: Iterable[RunScores], environment: str = ENVIRONMENT) -> dict:
    """marl-eval's raw-data dictionary of ``runs`` (see the module docstring); run keys are
    ``run_0, run_1, ...`` per (task, learner), in the order of the runs' ids."""
    tree: dict = {}
    by_cell: dict[tuple[str, str], list[RunScores]] = {}
    for r in runs:
        by_cell.setdefault((r.task, r.learner), []).append(r)
    for (task, learner), cell in sorted(
        by_cell.items(), key=lambda kv: (_task_order(kv[0][0]), kv[0][1])
    ):
        cell = sorted(cell, key=lambda r: (len(r.run), r.run))
        entry = tree.setdefault(environment, {}).setdefault(task, {}).setdefault(learner, {})
        for i, r in enumerate(cell):
            metrics = {
                "value": r.V.tolist(),
                "success": r.success.tolist(),
                "value_over_baseline": (r.V / r.V_base.mean()).tolist(),
            }
            entry[f"run_{i}"] = {
                "step_0": {"step_count": int(r.game_steps), **metrics},
                "absolute_metrics": metrics,
            }
    return tree


def score_arrays(
    runs: Iterable[RunScores],
) -> tuple[list[str], dict[str, dict[str, np.ndarray]]]:
    """(tasks, {metric: {learner: (runs, tasks) array}}) for rliable: the tasks every learner
    played (in scenario, then K order), each learner's runs those it has in all of them
    (sorted by run id); metrics :data:`SCORE_METRICS`."""
    runs = list(runs)
    learners = sorted({r.learner for r in runs})
    tasks_of = {name: {r.task for r in runs if r.learner == name} for name in learners}
    tasks = sorted(set.intersection(*tasks_of.values()), key=_task_order)
    if not tasks:
        raise ValueError("interop: the learners share no (scenario, K) to compare on")
    cell = {(r.learner, r.run, r.task): r for r in runs}
    scores: dict[str, dict[str, np.ndarray]] = {m: {} for m in SCORE_METRICS}
    for name in learners:
        ids = sorted({r.run for r in runs if r.learner == name}, key=lambda s: (len(s), s))
        ids = [i for i in ids if all((name, i, t) in cell for t in tasks)]
        scores["V_ratio"][name] = np.array(
            [[cell[name, i, t].V_ratio for t in tasks] for i in ids]
        ).reshape(len(ids), len(tasks))
        scores["success"][name] = np.array(
            [[cell[name, i, t].success_rate for t in tasks] for i in ids]
        ).reshape(len(ids), len(tasks))
    return tasks, scores


def write_scores(path: str | os.PathLike, tasks: list[str], scores: dict) -> None:
    """``scores`` ({metric: {learner: array}}) as an ``.npz`` (keys ``"<metric>:<learner>"``)."""
    learners = sorted({name for per in scores.values() for name in per})
    arrays = {f"{m}:{name}": a for m, per in scores.items() for name, a in per.items()}
    np.savez(path, tasks=np.array(tasks), learners=np.array(learners), **arrays)


def load_scores(path: str | os.PathLike) -> tuple[list[str], dict[str, dict[str, np.ndarray]]]:
    """(tasks, {metric: {learner: (runs, tasks) array}}) of a ``scores.npz``."""
    with np.load(path) as data:
        tasks = [str(t) for t in data["tasks"]]
        scores: dict[str, dict[str, np.ndarray]] = {}
        for key in data.files:
            if ":" in key:
                metric, name = key.split(":", 1)
                scores.setdefault(metric, {})[name] = data[key]
    return tasks, scores


def export(
    sources: Sequence[str | os.PathLike],
    out: str | os.PathLike,
    plots: bool = False,
    reps: int = 2000,
) -> list[Path]:
    """Write ``marl_eval.json`` and ``scores.npz`` (and with ``plots`` rliable's figures) of
    ``sources`` into ``out``; returns the written paths."""
    return write_exports(load_runs(sources), out, plots=plots, reps=reps)


def write_exports(
    runs: Sequence[RunScores], out: str | os.PathLike, plots: bool = False, reps: int = 2000
) -> list[Path]:
    """Write ``marl_eval.json`` and ``scores.npz`` of ``runs`` (and with ``plots`` rliable's
    figures) into ``out``; returns the written paths. ``ValueError`` when the learners share
    no task (nothing is written then), ``ImportError`` for ``plots`` without rliable."""
    tasks, scores = score_arrays(runs)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    json_path, npz_path = out / JSON_NAME, out / NPZ_NAME
    json_path.write_text(json.dumps(to_marl_eval(runs), indent=1) + "\n")
    write_scores(npz_path, tasks, scores)
    written = [json_path, npz_path]
    if plots:
        from relay_gym.evaluation.interop_plots import plot_rliable

        written += plot_rliable(scores["V_ratio"], out, reps=reps)
    return written
