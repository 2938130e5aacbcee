"""``relay-sweep report OUT``: the figures of a sweep per (algorithm, scenario, K), over seeds.

The report is a report of the grid: it reads the grid's cells from ``OUT/sweep.json``'s
``plan`` (written by the sweep before any cell starts; ``--grid GRID.yaml`` gives the grid file
instead) and states every cell (:func:`cell_states`): ``finished`` (its files pass every check
of :func:`relay_gym.sweep.cell_state.inspect`: the final model, exactly the grid's states, a summary
that agrees), ``failed`` (with the reason), ``running`` (a sweep holds the tree's lock),
``interrupted``, ``unfinished`` (with what is missing or wrong) or ``missing`` (never started).
Only finished cells enter the figures. When a cell is not finished or a sweep holds the lock,
the report is partial: ``report.md``'s first line says so and why, and ``relay-sweep report``
exits with status 1. ``cells.csv`` lists every cell (:data:`CELL_COLUMNS`), with the states
per seed its evaluation holds and its recipe (``from scratch`` or ``warm start from EXPERT``,
from the run's config.yaml ``settings.warm_start``); ``report.md`` lists every cell that is not
finished. A row's algorithm is labelled with its recipe in ``report.md`` (``mappo (warm start
from planner)``) and ``report.csv`` has it as ``recipe``.

It reads every finished cell's evaluation (``OUT/<name>/<scenario>/<K>/<seed>/eval/results.csv``:
the cell's model under the label ``<name>/<scenario>/<K>/<seed>`` and the baseline, on the same
states) and summarises each group with :func:`relay_gym.evaluation.stats.runs_states_summary`
(success, V mean, IQM of the seeds' mean V, V / baseline V, probability of improvement over the
baseline, each with a two-way stratified bootstrap interval over seeds and states; strata: the
R-bins of :func:`relay_gym.evaluation.stats.r_bins`).

A group is (algorithm, scenario, the cell's K, the evaluated K): a cell's model played at
several K (a grid's ``eval_agents``, for a team-size-invariant learner such as set-mappo) gives
a group per K its ``results.csv`` holds, every other cell one, at its own K. Each row says
which K the models were trained on (``trained_K``: the K of ``status.json``'s
``frames_per_k`` where the trainer records them, else the cell's K) and whether the evaluated K
is one of them (``zero_shot``: ``yes`` when it is not).

Written to ``OUT/report/`` (or ``--report-dir``): ``report.csv`` (one row per group, the columns
of :data:`REPORT_COLUMNS`), ``cells.csv``, ``report.md`` (the same as a Markdown table),
``v_ratio_vs_K.png`` (V / baseline V against the evaluated K, one panel per scenario, a line and
95% band per algorithm and trained K, filled markers at trained K, open ones at zero-shot K,
and the paper's MAPPO and MADDPG as black open squares and triangles,
:mod:`relay_gym.sweep.reference`) and
``learning_curves.png`` (``eval/V_over_baseline`` of relay-train's periodic evaluation against
game steps: the mean over seeds and a 95% bootstrap band, one panel per scenario and cell K),
and the finished cells in the field's formats (:mod:`relay_gym.sweep.report_interop`):
``marl_eval.json``, ``scores.npz`` and, with ``plots``, rliable's figures.
"""

from __future__ import annotations

import os
from pathlib import Path

from relay_gym.evaluation.stats import BOOTSTRAP_SEED, N_RESAMPLES
from relay_gym.sweep.report_cells import (  # noqa: F401  (re-exported: the report's names)
    CELL_COLUMNS,
    CELL_STATES,
    cell_states,
    load_plan,
    plan_cells,
    run_recipe,
    write_cells_csv,
)
from relay_gym.sweep.report_figures import (  # noqa: F401  (re-exported)
    mean_curve,
    plot_learning_curves,
    plot_ratio_vs_k,
    ratio_series,
)
from relay_gym.sweep.report_groups import (  # noqa: F401  (re-exported)
    REPORT_COLUMNS,
    Group,
    collect,
    summarize,
    trained_agents,
    write_csv,
)
from relay_gym.sweep.report_interop import write_interop
from relay_gym.sweep.report_markdown import format_markdown, status_line  # noqa: F401


def write_report(
    out: str | os.PathLike,
    report_dir: str | os.PathLike | None = None,
    n_resamples: int = N_RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
    figures: bool = True,
    grid: str | os.PathLike | None = None,
    plots: bool = False,
) -> tuple[list[Path], bool]:
    """Write the report of the grid (``grid``, default: ``OUT/sweep.json``'s plan) in the
    results tree ``out`` (module docstring); returns its files and whether it is complete.
    With ``plots`` also rliable's figures of the finished cells (``ImportError`` without
    rliable). ``ValueError`` when ``out`` is not a folder or the grid is not known."""
    from relay_gym.sweep.run import TreeLock

    out = Path(out)
    if not out.is_dir():
        raise ValueError(f"{str(out)!r} is not a folder (give a sweep's results tree)")
    plan = load_plan(out, grid)
    lock, holder = TreeLock(out), None
    try:
        lock.acquire()  # no sweep starts on the tree while it is being read
    except ValueError as exc:
        lock, holder = None, str(exc).split(";")[0]
    try:
        groups, states = collect(out, plan, sweep_running=holder is not None)
        rows = summarize(groups, n_resamples, seed)
        dest = Path(report_dir) if report_dir else out / "report"
        dest.mkdir(parents=True, exist_ok=True)
        written = [dest / "report.csv", dest / "report.md", dest / "cells.csv"]
        write_csv(written[0], rows)
        exported, not_exported = write_interop(groups, dest, plots, n_resamples)
        markdown = format_markdown(rows, states, holder)
        if not_exported:
            markdown += f"\nmarl_eval.json and scores.npz not written: {not_exported}.\n"
        written[1].write_text(markdown)
        write_cells_csv(written[2], states)
        written += exported
        if figures and rows:
            plot_ratio_vs_k(rows, dest / "v_ratio_vs_K.png")
            written.append(dest / "v_ratio_vs_K.png")
            if plot_learning_curves(groups, dest / "learning_curves.png", n_resamples, seed):
                written.append(dest / "learning_curves.png")
    finally:
        if lock is not None:
            lock.release()
    complete = holder is None and all(r["state"] == "finished" for r in states)
    return written, complete
