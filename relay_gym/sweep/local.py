"""The ``local`` backend: the cells as subprocesses of this machine, at most N at a time.

Each running cell has a thread that starts its commands and waits for them
(:func:`relay_gym.sweep.execute.run_cell`); the main thread only waits for results, so Ctrl-C and
SIGTERM reach it. On either, no new cell starts, every running command gets SIGTERM (relay-train
checkpoints, relay-eval keeps its chunks), and the call returns once they have exited, with the
stopped cells ``interrupted``. A result with ``fatal`` (a record that could not be written)
stops the sweep the same way.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait

from relay_gym.sweep.cells import Cell
from relay_gym.sweep.execute import Processes, Tools, run_cell


def run_local(
    cells: list[Cell],
    on_result: Callable[[dict], None],
    max_concurrent: int,
    cpus_per_run: int,
    tools: Tools,
    stop: threading.Event,
) -> None:
    """Run ``cells``, ``max_concurrent`` at a time; ``on_result`` gets each cell's result as it
    ends. Returns when all are done, or (after ``stop`` is set or a KeyboardInterrupt) when the
    running ones have been stopped; the KeyboardInterrupt is then re-raised."""
    processes = Processes()
    pool = ThreadPoolExecutor(max_workers=max(1, max_concurrent), thread_name_prefix="cell")
    pending: dict[Future, Cell] = {}
    interrupted: BaseException | None = None
    try:
        for cell in cells:
            pending[pool.submit(run_cell, cell, tools, cpus_per_run, stop, processes)] = cell
        while pending:
            done, _ = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for future in done:
                pending.pop(future)
                result = future.result()
                on_result(result)
                if result.get("fatal"):
                    stop.set()
            if stop.is_set():
                break
    except KeyboardInterrupt as exc:
        interrupted = exc
    finally:
        if pending:
            stop.set()
            processes.terminate_all()
            for future in pending:
                future.cancel()
            _drain(pending, on_result)
        pool.shutdown(wait=True)
    if interrupted is not None:
        raise interrupted


def _drain(pending: dict[Future, Cell], on_result: Callable[[dict], None]) -> None:
    """Wait for the cells that were running when the sweep stopped (a second Ctrl-C does not
    abandon them: their commands are already stopping)."""
    while True:
        live = [f for f in pending if not f.cancelled()]
        if not live:
            return
        try:
            done, _ = wait(live, timeout=0.5)
        except KeyboardInterrupt:
            continue
        for future in done:
            pending.pop(future)
            on_result(future.result())
