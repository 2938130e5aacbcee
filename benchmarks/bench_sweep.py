"""The scheduler's own overhead per cell of relay-sweep, on the local and the Ray backends.

    .venv/bin/python benchmarks/bench_sweep.py [--cells 20] [--backend local ray]

Each cell's relay-train and relay-eval are replaced by the stand-ins of tests/sweep_stub.py (they
write the files relay-sweep reads and exit), so what is left of the sweep's wall time beyond the
commands' own wall time is the scheduler's: expanding the grid, reading each cell's state,
writing its record, starting its processes and collecting its result (with Ray: also ray.init,
the task round trips and ray.shutdown). One cell at a time, so

    overhead per cell = (sweep wall time - sum of the commands' wall times) / cells

and the in-cell part of it (a cell's wall time less its commands', measured inside the cell) is
printed as well. A second sweep of the finished grid measures the cost of skipping a cell. For
Ray, the sweep is measured twice: once starting its own local instance (ray.init and
ray.shutdown included, spread over the cells), once on an instance started before (the
per-cell cost alone; the start is printed on its own).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from relay_gym.sweep.grid import load_grid  # noqa: E402
from relay_gym.sweep.run import run_sweep  # noqa: E402

STUB = ROOT / "tests" / "sweep_stub.py"


def measure(backend: str, n_cells: int, folder: Path, tag: str = "") -> dict:
    grid_path = folder / f"grid_{backend}{tag}.yaml"
    grid_path.write_text(json.dumps({
        "out": str(folder / f"{backend}{tag}"), "algorithms": ["ppo"], "scenarios": ["iso"],
        "agents": [1], "seeds": list(range(n_cells)), "steps": 2, "eval": {"n_states": 10},
    }))  # fmt: skip
    grid = load_grid(grid_path)
    tools = {"relay-train": [sys.executable, str(STUB), "train"],
             "relay-eval": [sys.executable, str(STUB), "eval"]}  # fmt: skip

    def sweep_once():  # noqa: ANN202 - the scheduler alone (the settings check: once per run)
        return run_sweep(grid, backend=backend, max_concurrent=1, progress_bar=False,
                         tools=tools, check_settings=False)  # fmt: skip

    t0 = time.perf_counter()
    s = sweep_once()
    wall = time.perf_counter() - t0
    assert s.count("finished") == n_cells, s.results
    t1 = time.perf_counter()
    again = sweep_once()
    skip_wall = time.perf_counter() - t1
    assert again.skipped == n_cells
    return {
        "backend": backend + tag,
        "cells": n_cells,
        "wall_s": wall,
        "commands_s": s.commands_s,
        "per_cell_s": (wall - s.commands_s) / n_cells,
        "in_cell_s": s.overhead_per_cell_s,
        "skip_per_cell_s": skip_wall / n_cells,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cells", type=int, default=20)
    p.add_argument("--backend", nargs="+", default=["local", "ray"], choices=["local", "ray"])
    args = p.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for backend in args.backend:
            if backend == "ray":
                try:
                    import ray  # noqa: F401
                except ImportError:
                    print("ray: not installed (pip install 'relay-gym[ray]'); skipped")
                    continue
            rows.append(measure(backend, args.cells, Path(tmp)))
            if backend == "ray":
                import ray

                t0 = time.perf_counter()
                ray.init(include_dashboard=False, log_to_driver=False)
                start = time.perf_counter() - t0
                try:
                    rows.append(measure(backend, args.cells, Path(tmp), " (started before)"))
                finally:
                    t1 = time.perf_counter()
                    ray.shutdown()
                    stop = time.perf_counter() - t1
                print(f"ray.init {start:.1f} s, ray.shutdown {stop:.1f} s")
    print("| backend | cells | sweep wall s | commands s | overhead per cell s | "
          "of it in the cell s | skipping a finished cell s |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['backend']} | {r['cells']} | {r['wall_s']:.2f} | {r['commands_s']:.2f} | "
            f"{r['per_cell_s']:.3f} | {r['in_cell_s']:.3f} | {r['skip_per_cell_s']:.4f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
