"""A sweep: the cells of a grid brought to ``finished`` on a backend, with one progress bar.

:func:`run_sweep` expands the grid, counts the cells already finished (they are skipped without
starting anything), hands the others to the backend (:mod:`relay_gym.sweep.local` or
:mod:`relay_gym.sweep.ray_scheduler`) and writes ``OUT/sweep.json``: the grid (its path and
:func:`grid_plan`, what ``relay-sweep report`` reads to know every cell, also in a moved tree),
``"state": "running"`` before any cell starts, then every cell's state, the counts of
:class:`SweepSummary` and the time the sweep itself took beyond its commands. SIGTERM and SIGHUP
are handled like Ctrl-C: running commands are stopped (relay-train checkpoints first), finished
cells stay, and a sweep started again with the same grid continues where this one stopped. A
record that cannot be written (a full disk) stops the sweep before any further command
(:attr:`SweepSummary.fatal`, one line): nothing is half-written and nothing is moved aside.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from relay_gym.models.folder_lock import FolderLock
from relay_gym.sweep.cell_state import inspect, progress
from relay_gym.sweep.cells import Cell, eval_command, expand, train_command
from relay_gym.sweep.execute import Tools, default_tools
from relay_gym.sweep.grid import Grid
from relay_gym.sweep.records import RecordError, describe_os_error, write_json
from relay_gym.sweep.settings_check import drift_note, labelled, recipe, settings_drift

BACKENDS = ("local", "ray")
SWEEP_RECORD = "sweep.json"
#: The signals a sweep stops on (like Ctrl-C), besides SIGINT.
STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)
#: The driver's lock on the results tree: one sweep per tree at a time.
SWEEP_LOCK = "relay-sweep.lock"
#: What the plan of a dry run says of a cell ``--only`` leaves out (the end of its line).
NOT_SELECTED = ": not selected (--only)"
SWEEP_REFUSAL = (
    "{folder}: another relay-sweep (pid {pid}) is running on this results tree; wait for it or "
    "use another out"
)


class TreeLock(FolderLock):
    """An exclusive ``flock`` on ``OUT/relay-sweep.lock`` for the length of a sweep (the harness's
    folder lock: released when the process ends, also by SIGKILL); ``ValueError`` naming the
    holder when taken."""

    def __init__(self, root: Path) -> None:
        super().__init__(root, SWEEP_LOCK, SWEEP_REFUSAL)


class SweepInterrupted(KeyboardInterrupt):
    """The sweep was stopped by Ctrl-C or SIGTERM (``signum`` says which)."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__()
        self.signum = signum


@dataclass
class SweepSummary:
    """What a sweep did: per-cell results and timings."""

    n_cells: int
    skipped: int = 0
    results: list[dict] = field(default_factory=list)
    wall_s: float = 0.0
    interrupted: bool = False
    fatal: str | None = None
    """Why the sweep stopped on its own (a record it could not write), one line; else None."""
    not_selected: int = 0
    """Cells ``--only`` left out (untouched)."""

    def count(self, state: str) -> int:
        return sum(r["state"] == state for r in self.results)

    @property
    def trained(self) -> int:
        """Cells finished in this sweep whose relay-train ran in it (a failed or interrupted
        cell is not counted, whatever it ran)."""
        return sum(bool(r.get("trained")) and r["state"] == "finished" for r in self.results)

    @property
    def retried(self) -> int:
        """Cells of this sweep that needed a second attempt (whatever their end)."""
        return sum(bool(r.get("retried")) for r in self.results)

    def counts(self) -> dict[str, int]:
        """Every count of the summary line, by name (also in sweep.json)."""
        return {"cells": self.n_cells, "already_finished": self.skipped,
                "finished_now": self.count("finished"), "trained": self.trained,
                "retried": self.retried, "failed": self.count("failed"),
                "interrupted": self.count("interrupted"),
                "not_selected": self.not_selected}  # fmt: skip

    @property
    def commands_s(self) -> float:
        """Wall time of every command the sweep ran (relay-train, relay-eval), summed."""
        return sum(r["seconds"].get("train", 0.0) + r["seconds"].get("eval", 0.0)
                   for r in self.results if r.get("seconds"))  # fmt: skip

    @property
    def overhead_per_cell_s(self) -> float:
        """Mean over the cells run of the cell's wall time less its commands' (reading its
        state, writing its record, starting the commands; NaN when no cell ran). With one cell
        at a time, ``(wall_s - commands_s) / cells`` adds the sweep's start and end
        (benchmarks/bench_sweep.py measures both)."""
        ran = [r["seconds"] for r in self.results if r.get("seconds", {}).get("cell")]
        if not ran:
            return float("nan")
        return sum(s["cell"] - s.get("train", 0.0) - s.get("eval", 0.0) for s in ran) / len(ran)


def default_concurrency(cpus_per_run: int) -> int:
    """Cells at once on the local backend: this machine's CPUs / CPUs per run (at least 1)."""
    return max(1, (os.cpu_count() or 1) // max(1, cpus_per_run))


def plan_lines(cells: Iterable[Cell], settings: Mapping[tuple, object] | None = None,
               only: Callable[[Cell], bool] | None = None) -> Iterator[str]:  # fmt: skip
    """The commands a sweep would run next, one cell per line group (``--dry-run``), cell by
    cell (a generator: a large grid is never held in memory). ``settings`` ((name, scenario, K)
    -> resolved RunSettings, :func:`relay_gym.sweep.settings_check.resolve_grid_settings`)
    labels each cell with its recipe (``mappo (warm start from planner)``) and names a started
    cell trained with other settings than those
    (:func:`~relay_gym.sweep.settings_check.settings_drift`); a cell ``only`` (the ``--only``
    selection) leaves out gets one line, :data:`NOT_SELECTED`."""
    for cell in cells:
        label = cell.label()
        if settings is not None and (cell.name, cell.scenario, cell.agents) in settings:
            ws = getattr(settings[(cell.name, cell.scenario, cell.agents)], "warm_start", None)
            label = label.replace(cell.name, labelled(cell.name, recipe(ws)), 1)
        if only is not None and not only(cell):
            yield f"# {label}{NOT_SELECTED}"
            continue
        found = inspect(cell)
        state = found.state
        notes = [found.reason] if found.reason else []
        if settings is not None and state not in ("new", "restart"):
            drift = settings_drift(cell, settings)
            notes += [drift_note(drift)] if drift else []
        yield f"# {label}: {state}" + "".join(f" ({n})" for n in notes)
        if state in ("finished", "broken"):
            continue
        if state in ("new", "resume", "restart"):
            yield " ".join(train_command(cell, resume=state == "resume"))
        yield f"(cd {cell.out} && {' '.join(eval_command(cell))})"


def grid_plan(grid: Grid) -> dict:
    """What of the grid defines its cells and their evaluations (sweep.json's ``plan``)."""
    return {
        "algorithms": [{"name": a.name, "algo": a.algo, "steps": a.steps_record(),
                        "eval_agents": list(a.eval_agents), "play": a.play,
                        "scenarios": list(grid.scenarios_of(a)),
                        "agents": list(grid.agents_of(a)),
                        "agents_by_scenario": {s: list(ks) for s, ks in a.agents_by_scenario}}
                       for a in grid.algorithms],
        "scenarios": list(grid.scenarios),
        "agents": list(grid.agents),
        "seeds": list(grid.seeds),
        "eval": {"n_states": grid.eval_n_states, "seed": grid.eval_seed},
    }  # fmt: skip


#: The signals received by the running sweep (Ray re-raises a KeyboardInterrupt of its own
#: from ray.wait, so the signal number cannot ride on the exception).
_RECEIVED: list[int] = []


def _raise_interrupted(signum: int, frame: object) -> None:
    _RECEIVED.append(signum)
    raise SweepInterrupted(signum)


def run_sweep(
    grid: Grid,
    backend: str = "local",
    address: str | None = None,
    max_concurrent: int | None = None,
    cpus_per_run: int = 1,
    progress_bar: bool = True,
    tools: Tools | None = None,
    out: str | os.PathLike | None = None,
    check_settings: bool = True,
    only: Callable[[Cell], bool] | None = None,
) -> SweepSummary:
    """Run the grid's unfinished cells (module docstring); with ``only`` (the ``--only``
    selection, :mod:`relay_gym.sweep.selection`) those it selects, the others untouched and
    counted as not selected. ``tools`` replaces the relay-train /
    relay-eval programs (benchmarks); ``out`` the grid's results tree. ``check_settings``
    resolves every cell's relay-train settings first
    (:func:`relay_gym.sweep.settings_check.resolve_grid_settings`: a
    :class:`~relay_gym.sweep.grid.GridError` before anything runs). Raises
    :class:`SweepInterrupted` after a Ctrl-C, SIGTERM or SIGHUP, once the running cells have
    stopped."""
    if backend not in BACKENDS:
        raise ValueError(f"backend: got {backend!r}; allowed: {', '.join(BACKENDS)}")
    if cpus_per_run < 1:
        raise ValueError(f"--cpus-per-run: got {cpus_per_run}; must be >= 1")
    if max_concurrent is not None and max_concurrent < 1:
        raise ValueError(f"--max-concurrent: got {max_concurrent}; must be >= 1")
    t0 = time.perf_counter()
    if check_settings:
        from relay_gym.sweep.settings_check import resolve_grid_settings

        resolve_grid_settings(grid)
    cells = expand(grid, out)
    root = Path(cells[0].out)
    if root.exists() and not root.is_dir():
        raise ValueError(f"out: {str(root)!r} is a file, not a folder (the results tree)")
    lock = TreeLock(root)
    try:
        root.mkdir(parents=True, exist_ok=True)
        lock.acquire()
    except OSError as exc:  # a full disk, a read-only tree: nothing started
        summary = SweepSummary(n_cells=len(cells))
        summary.fatal = (f"cannot take the tree's lock {root / SWEEP_LOCK}: "
                         f"{describe_os_error(exc)}")  # fmt: skip
        return summary
    try:
        return _run_locked(grid, cells, root, backend, address, max_concurrent, cpus_per_run,
                           progress_bar, tools, t0, only)  # fmt: skip
    finally:
        lock.release()


def _run_locked(
    grid: Grid,
    cells: list[Cell],
    root: Path,
    backend: str,
    address: str | None,
    max_concurrent: int | None,
    cpus_per_run: int,
    progress_bar: bool,
    tools: Tools | None,
    t0: float,
    only: Callable[[Cell], bool] | None = None,
) -> SweepSummary:
    chosen = cells if only is None else [c for c in cells if only(c)]
    todo = [c for c in chosen if progress(c) != "finished"]
    summary = SweepSummary(n_cells=len(cells), skipped=len(chosen) - len(todo),
                           not_selected=len(cells) - len(chosen))  # fmt: skip
    bar = tqdm(total=len(chosen), initial=summary.skipped, unit="cell", desc="relay-sweep",
               disable=not progress_bar, dynamic_ncols=True)  # fmt: skip
    lock = threading.Lock()

    def on_result(result: dict) -> None:
        with lock:
            summary.results.append(result)
            if result["state"] in ("finished", "failed"):
                bar.update(1)
            bar.set_postfix(failed=summary.count("failed"), refresh=False)

    stop = threading.Event()
    _RECEIVED.clear()
    in_main = threading.current_thread() is threading.main_thread()
    previous = {}
    if in_main:
        previous = {sig: signal.signal(sig, _raise_interrupted) for sig in STOP_SIGNALS}
    path = root / SWEEP_RECORD
    try:
        _write_record(path, grid, backend, cells, summary, running=True)
    except RecordError as exc:  # nothing started: the tree cannot hold the sweep's records
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        bar.close()
        summary.fatal = str(exc)
        return summary
    try:
        if backend == "local":
            from relay_gym.sweep.local import run_local

            run_local(todo, on_result, max_concurrent or default_concurrency(cpus_per_run),
                      cpus_per_run, tools or default_tools(), stop)  # fmt: skip
        elif todo:
            from relay_gym.sweep.ray_scheduler import run_ray

            run_ray(todo, on_result, max_concurrent, cpus_per_run, tools, stop, address)
    except KeyboardInterrupt as exc:
        summary.interrupted = True
        signum = exc.signum if isinstance(exc, SweepInterrupted) else signal.SIGINT
        signum = _RECEIVED[0] if _RECEIVED else signum
        raise SweepInterrupted(signum) from None
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        bar.close()
        summary.wall_s = time.perf_counter() - t0
        fatal = [r["fatal"] for r in summary.results if r.get("fatal")]
        if fatal and summary.fatal is None:
            summary.fatal = fatal[0]
        try:
            _write_record(path, grid, backend, cells, summary)
        except RecordError as exc:
            summary.fatal = summary.fatal or str(exc)
    return summary


def _write_record(path: Path, grid: Grid, backend: str, cells: list[Cell], s: SweepSummary,
                  running: bool = False) -> None:  # fmt: skip
    doc = {
        "grid": str(grid.path),
        "plan": grid_plan(grid),
        "state": "running" if running else ("interrupted" if s.interrupted else "done"),
        "backend": backend,
        "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "counts": s.counts(),
        "fatal": s.fatal,
        "cells": {c.rel: "todo" if running else progress(c) for c in cells},
        "ray_nodes": sorted({r["node"] for r in s.results if r.get("node")}),
        "skipped": s.skipped,
        "ran": len(s.results),
        "failed": s.count("failed"),
        "interrupted": s.interrupted,
        "wall_s": round(s.wall_s, 3),
        "commands_s": round(s.commands_s, 3),
        "overhead_per_cell_s": None if not s.results else round(s.overhead_per_cell_s, 3),
    }
    write_json(path, doc)
