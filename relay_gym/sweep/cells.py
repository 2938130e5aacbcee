"""The cells of a grid: one (algorithm, scenario, K, seed) each, its folders, its command lines
and how far it got.

Layout of the results tree ``OUT`` (every path below is fixed by the cell)::

    OUT/<name>/<scenario>/<K>/<seed>/          the relay-train run folder (config.yaml, status.json,
                                               checkpoints/, final_model.*, tb/)
    OUT/<name>/<scenario>/<K>/<seed>/eval/     the relay-eval run folder of that model and the
                                               baseline on the grid's fixed states
    OUT/<name>/<scenario>/<K>/<seed>.log       the output of every command the sweep ran for it
    OUT/<name>/<scenario>/<K>/<seed>.cell.json the sweep's record (:mod:`relay_gym.sweep.execute`)

The log and the record sit beside the run folder, not in it: relay-train refuses to start a new
run in a folder that already holds files. relay-eval runs in ``OUT`` with the run folder's path
relative to it, so the policy's label in ``results.csv`` is ``<name>/<scenario>/<K>/<seed>``.

How far a cell got, read from those files alone and every file checked:
:mod:`relay_gym.sweep.cell_state`.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

from relay_gym.sweep.grid import Algorithm, Grid


@dataclass(frozen=True)
class Cell:
    """One run of the grid and its evaluation (everything a worker needs; picklable)."""

    out: str  # absolute path of the results tree
    name: str
    algo: str
    scenario: str
    agents: int
    seed: int
    steps: int
    hyperparams: str | None = None
    overrides: tuple[str, ...] = ()
    view: str | None = None
    critic: str | None = None
    action_type: str | None = None
    eval_n_states: int = 10_000
    eval_seed: int = 0
    eval_agents: tuple[int, ...] = ()
    """K the evaluation plays the model at (empty: ``agents``)."""
    defaults: str | None = None
    """relay-train's ``--defaults`` (None: not given)."""
    warm_start: str | None = None
    """relay-train's ``--warm-start`` expert (None: not given)."""
    play: str = "final"
    """Which model of the run relay-eval plays: ``final`` or ``best``."""

    @property
    def key(self) -> tuple[str, str, int, int]:
        """(name, scenario, K, seed)."""
        return (self.name, self.scenario, self.agents, self.seed)

    @property
    def rel(self) -> str:
        """The run folder relative to ``out`` (also the policy's label in the evaluation)."""
        return f"{self.name}/{self.scenario}/{self.agents}/{self.seed}"

    @property
    def run_dir(self) -> Path:
        return Path(self.out) / self.rel

    @property
    def eval_dir(self) -> Path:
        return self.run_dir / "eval"

    @property
    def log_path(self) -> Path:
        return self.run_dir.with_name(f"{self.seed}.log")

    @property
    def record_path(self) -> Path:
        return self.run_dir.with_name(f"{self.seed}.cell.json")

    def label(self) -> str:
        """A short name for messages: ``name scenario K=k seed=s``."""
        return f"{self.name} {self.scenario} K={self.agents} seed={self.seed}"

    def as_dict(self) -> dict:
        d = asdict(self)
        d["overrides"] = list(self.overrides)
        d["eval_agents"] = list(self.eval_agents)
        return d


def _cell(grid: Grid, out: Path, a: Algorithm, scenario: str, K: int, seed: int) -> Cell:
    return Cell(
        out=str(out),
        name=a.name,
        algo=a.algo,
        scenario=scenario,
        agents=K,
        seed=seed,
        steps=a.steps_at(K),
        hyperparams=str(a.hyperparams) if a.hyperparams else None,
        overrides=a.overrides,
        view=a.view,
        critic=a.critic,
        action_type=a.action_type,
        eval_n_states=grid.eval_n_states,
        eval_seed=grid.eval_seed,
        eval_agents=a.eval_agents,
        defaults=a.defaults,
        warm_start=a.warm_start,
        play=a.play,
    )


def iter_cells(grid: Grid, out: str | os.PathLike | None = None) -> Iterator[Cell]:
    """Every cell of ``grid``, one at a time (a dry run of a large grid holds none in memory):
    algorithm-major, then scenario, K and seed in the file's order; ``out`` (default: the
    grid's) is made absolute."""
    root = Path(out if out is not None else grid.out).resolve()
    for a in grid.algorithms:
        for s in grid.scenarios_of(a):
            for K in grid.agents_of(a, s):
                for seed in grid.seeds:
                    yield _cell(grid, root, a, s, K, seed)


def expand(grid: Grid, out: str | os.PathLike | None = None) -> list[Cell]:
    """:func:`iter_cells` as a list."""
    return list(iter_cells(grid, out))


def train_command(cell: Cell, resume: bool = False) -> list[str]:
    """The ``relay-train`` command line of the cell (``--resume`` to continue it)."""
    cmd = ["relay-train", "--algo", cell.algo, "--scenario", cell.scenario,
           "--agents", str(cell.agents), "--steps", str(cell.steps), "--seed", str(cell.seed),
           "--out", str(cell.run_dir)]  # fmt: skip
    for flag, value in (("--view", cell.view), ("--critic", cell.critic),
                        ("--action-type", cell.action_type),
                        ("--hyperparams", cell.hyperparams), ("--defaults", cell.defaults),
                        ("--warm-start", cell.warm_start)):  # fmt: skip
        if value:
            cmd += [flag, value]
    if cell.overrides:
        cmd += ["--set", *cell.overrides]
    cmd.append("--no-progress")
    if resume:
        cmd.append("--resume")
    return cmd


def eval_command(cell: Cell, workers: int = 1) -> list[str]:
    """The ``relay-eval`` command line of the cell, run in ``cell.out``: the model of its run
    folder that ``play`` names (the final or the best) and the baseline on the grid's first
    ``eval_n_states`` fixed states of K (of every K of ``eval_agents`` when given)."""
    agents = [str(k) for k in (cell.eval_agents or (cell.agents,))]
    return ["relay-eval", "--policy", cell.rel, "--run-model", cell.play,
            "--scenario", cell.scenario, "--agents", *agents,
            "--n-states", str(cell.eval_n_states), "--seed", str(cell.eval_seed),
            "--out", f"{cell.rel}/eval", "--workers", str(max(1, workers)),
            "--no-progress"]  # fmt: skip
