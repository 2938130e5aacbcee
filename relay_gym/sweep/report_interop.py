"""The report's results in the field's formats: marl-eval's JSON and rliable's score arrays.

``relay-sweep report`` writes ``marl_eval.json`` and ``scores.npz``
(:mod:`relay_gym.evaluation.interop`) of the report's groups, that is of the grid's finished
cells only: a failed, unfinished or missing cell never enters them, even where its folder holds
an evaluation. A group's seeds are the runs, its (scenario, evaluated K) the task. A learner is
the grid's algorithm name; where cells of one name at several K were played at the same K
(``eval_agents``), each cell K is a learner of its own, ``<name> (cell K <K>)``, so that no
(learner, run, task) is written twice.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from relay_gym.evaluation.interop import RunScores, status_game_steps, write_exports

if TYPE_CHECKING:
    from relay_gym.sweep.report_groups import Group

#: The line ``relay-sweep report --plots`` prints when rliable is not installed.
RLIABLE_MISSING = (
    "--plots needs rliable: pip install -e '.[rliable]'; the report is written without its figures"
)


def rliable_installed() -> bool:
    """Whether rliable can be imported (the optional extra ``rliable``)."""
    import importlib.util

    return importlib.util.find_spec("rliable") is not None


def _learner_names(groups: Sequence[Group]) -> dict[tuple[str, int], str]:
    """{(name, cell K): learner}: the name, or ``<name> (cell K <K>)`` where two cells of the
    name were played on the same (scenario, K)."""
    tasks: dict[str, list[tuple[str, int]]] = {}
    for g in groups:
        tasks.setdefault(g.name, []).append((g.scenario, g.K))
    shared = {name for name, t in tasks.items() if len(t) != len(set(t))}
    return {(g.name, g.cell_K): f"{g.name} (cell K {g.cell_K})" if g.name in shared else g.name
            for g in groups}  # fmt: skip


def runs_of_groups(groups: Sequence[Group]) -> list[RunScores]:
    """One :class:`RunScores` per (group, seed): the seed's V and success on the group's common
    states, the baseline's V on them, the game steps of the seed's ``status.json``."""
    learner = _learner_names(groups)
    return [
        RunScores(learner[g.name, g.cell_K], str(seed), g.scenario, g.K, g.idx, g.V[i],
                  g.success[i], g.V_base, game_steps=status_game_steps(run))
        for g in groups
        for i, (seed, run) in enumerate(zip(g.seeds, g.runs, strict=True))
    ]  # fmt: skip


def write_interop(
    groups: Sequence[Group], dest: str | os.PathLike, plots: bool = False, reps: int = 2000
) -> tuple[list[Path], str | None]:
    """Write ``marl_eval.json`` and ``scores.npz`` of ``groups`` (with ``plots`` also rliable's
    figures) into ``dest``; returns the written paths and, when nothing could be written (no
    group, or learners that share no (scenario, K)), the one-line reason."""
    if not groups:
        return [], "no finished cell to export"
    try:
        return write_exports(runs_of_groups(groups), dest, plots=plots, reps=reps), None
    except ValueError as exc:
        return [], str(exc)
