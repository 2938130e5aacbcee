"""The cells of a report's grid and their states (``cells.csv``; :func:`cell_states`).

A cell is ``finished`` (its files pass every check of :func:`relay_gym.sweep.cell_state.inspect`),
``failed`` (with the reason), ``running`` (a sweep holds the tree's lock), ``interrupted``,
``unfinished`` (with what is missing or wrong) or ``missing`` (never started).
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

from relay_gym.evaluation.results import read_results
from relay_gym.models.run_folder import read_status
from relay_gym.sweep.cell_state import inspect, read_record
from relay_gym.sweep.cells import Cell
from relay_gym.sweep.settings_check import FROM_SCRATCH, recipe

#: cells.csv's columns: every cell of the grid, its state, why, and what its files hold.
CELL_COLUMNS = ["algorithm", "scenario", "K", "seed", "state", "reason", "n_states",
                "game_steps", "train_minutes", "recipe"]  # fmt: skip
#: What :func:`cell_states` calls a cell.
CELL_STATES = ("finished", "failed", "running", "interrupted", "unfinished", "missing")


def run_recipe(run: Path) -> str:
    """``from scratch`` or ``warm start from EXPERT``: the ``warm_start`` of the run's resolved
    settings (config.yaml's ``settings``)."""
    import yaml

    try:
        doc = yaml.safe_load((run / "config.yaml").read_text())
        ws = doc["settings"].get("warm_start")
    except (OSError, ValueError, yaml.YAMLError, KeyError, TypeError, AttributeError):
        return FROM_SCRATCH
    return recipe(ws)


def load_plan(out: str | os.PathLike, grid: str | os.PathLike | None = None) -> dict:
    """The grid's plan (:func:`relay_gym.sweep.run.grid_plan`): from the grid file ``grid``
    when given, else from ``OUT/sweep.json``; ``ValueError`` when there is neither."""
    from relay_gym.sweep.run import SWEEP_RECORD, grid_plan

    if grid is not None:
        from relay_gym.sweep.grid import load_grid

        return grid_plan(load_grid(grid))
    path = Path(out) / SWEEP_RECORD
    try:
        plan = json.loads(path.read_text())["plan"]
    except FileNotFoundError:
        raise ValueError(f"{str(out)!r} has no {SWEEP_RECORD} (the grid of its sweep); give "
                         "the grid file with --grid") from None  # fmt: skip
    except (OSError, ValueError, KeyError, TypeError):
        raise ValueError(f"{str(path)!r} holds no grid plan (not written by this relay-sweep, "
                         "or damaged); give the grid file with --grid") from None  # fmt: skip
    return plan


def plan_cells(out: str | os.PathLike, plan: dict) -> list[Cell]:
    """Every cell of ``plan`` in the tree ``out`` (as :func:`relay_gym.sweep.cells.expand`)."""
    root = str(Path(out).resolve())
    ev = plan["eval"]
    return [Cell(out=root, name=a["name"], algo=a["algo"], scenario=s, agents=K, seed=seed,
                 steps=_plan_steps(a["steps"], K), eval_n_states=ev["n_states"],
                 eval_seed=ev["seed"], eval_agents=tuple(a.get("eval_agents") or ()),
                 play=a.get("play", "final"))
            for a in plan["algorithms"] for s in a.get("scenarios", plan["scenarios"])
            for K in (a.get("agents_by_scenario") or {}).get(s, a.get("agents", plan["agents"]))
            for seed in plan["seeds"]]  # fmt: skip


def _plan_steps(steps: int | dict, K: int) -> int:
    """A plan's ``steps`` at K: one number, or ``{"K": steps}`` (steps given per K)."""
    return int(steps[str(K)]) if isinstance(steps, dict) else int(steps)


def _last_error(record: dict) -> str:
    errors = record.get("errors") or []
    if not errors:
        return "failed (no error recorded)"
    last = errors[-1]
    tail = (last.get("tail") or "").strip().splitlines()
    return f"{last.get('phase')}, exit status {last.get('rc')}: {tail[-1] if tail else ''}"


def _n_states(cell: Cell) -> str:
    """The states per evaluated K the cell's results hold for its model (``K:n`` each)."""
    path = cell.eval_dir / "results.csv"
    if not path.is_file():
        return ""
    table = read_results(path)
    mine = table["policy"] == cell.rel
    ks = sorted({int(k) for k in table["K"][mine]})
    return " ".join(f"{K}:{int((mine & (table['K'] == K)).sum())}" for K in ks)


def _game_steps(status: dict) -> str:
    steps = status.get("game_steps")
    return "" if steps is None else str(steps)


def _train_minutes(status: dict) -> str:
    """relay-train's wall clock (status.json ``elapsed_s``) in minutes, one decimal."""
    elapsed = status.get("elapsed_s")
    return f"{float(elapsed) / 60:.1f}" if isinstance(elapsed, (int, float)) else ""


def cell_states(cells: list[Cell], sweep_running: bool) -> list[dict]:
    """One row per cell (:data:`CELL_COLUMNS`): its state (:data:`CELL_STATES`, module
    docstring), the reason when it is not finished, what its files hold."""
    rows = []
    for cell in cells:
        found, status = inspect(cell), read_status(cell.run_dir)
        record = read_record(cell)
        kept = record.get("state")
        reason = found.reason
        if found.state == "finished":
            state, reason = "finished", ""
        elif found.state == "broken":
            state = "failed"
        elif kept == "running":
            state = "running" if sweep_running else "interrupted"
            if not sweep_running:
                reason = reason or "its sweep ended without finishing it (killed?)"
        elif kept == "failed":
            state, reason = "failed", _last_error(record)
        elif kept == "interrupted":
            state = "interrupted"
        elif found.state == "new" and not record:
            state, reason = "missing", "never started"
        else:
            state = "unfinished"
            reason = reason or f"not finished ({found.state})"
        rows.append({"algorithm": cell.name, "scenario": cell.scenario, "K": cell.agents,
                     "seed": cell.seed, "state": state, "reason": reason,
                     "n_states": _n_states(cell), "game_steps": _game_steps(status),
                     "train_minutes": _train_minutes(status),
                     "recipe": run_recipe(cell.run_dir)})  # fmt: skip
    return rows


def write_cells_csv(path: Path, states: list[dict]) -> None:
    """:func:`cell_states` as a CSV with :data:`CELL_COLUMNS`."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CELL_COLUMNS)
        w.writeheader()
        w.writerows(states)
