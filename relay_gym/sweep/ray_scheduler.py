"""The ``ray`` backend: each cell a Ray task of ``--cpus-per-run`` CPUs, on a local Ray instance
or the cluster at ``--address``.

The task runs :func:`relay_gym.sweep.execute.run_cell` on whichever node Ray picks, so ``OUT``
must be on a filesystem every node sees at the same path, and relay-gym must be installed on
every node (docs/cluster.md). At most ``max_concurrent`` tasks are submitted at once (default:
as many as the cluster's CPUs allow). On Ctrl-C or SIGTERM the driver creates the sweep's stop
file ``OUT/.relay-sweep-stop-<id>``, which every task polls: the task stops its command with
SIGTERM (relay-train checkpoints) and returns. (``ray.cancel`` without ``force`` did not reach a
task blocked in ``Popen.wait`` with Ray 2.60.) The driver waits for the tasks, cancels with
``force`` those still running after the commands' grace time, removes the stop file, and shuts
Ray down if it started it; with ``--address`` the cluster itself is left running. An instance
the driver starts is guarded (:mod:`relay_gym.sweep.ray_guard`): if the driver dies without
shutting it down (SIGKILL), the cells' commands get SIGTERM (relay-train checkpoints) and no
Ray process outlives the driver by more than the guard's grace and kill times.
"""

from __future__ import annotations

import threading
import time
import uuid
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path

from relay_gym.evaluation.ray_backend import ray_session, require_ray, task_error
from relay_gym.sweep.cells import Cell
from relay_gym.sweep.execute import STOP_GRACE_S, Tools, run_cell
from relay_gym.sweep.ray_guard import RayGuard, commands_outlive_workers

#: Seconds the driver waits for cancelled tasks beyond the commands' own grace time.
CANCEL_WAIT_S = STOP_GRACE_S + 30.0


def _task(cell: Cell, tools: Tools | None, cpus: int, stop_file: str) -> dict:
    """The body of a cell's Ray task (tools None: those installed on the node); the result
    names the Ray node that ran it (``node``)."""
    import ray

    result = run_cell(cell, tools, cpus, stop_file=stop_file)
    result["node"] = ray.get_runtime_context().get_node_id()
    return result


def run_ray(
    cells: list[Cell],
    on_result: Callable[[dict], None],
    max_concurrent: int | None,
    cpus_per_run: int,
    tools: Tools | None,
    stop: threading.Event,
    address: str | None = None,
) -> None:
    """Run ``cells`` as Ray tasks (module docstring); ``on_result`` as in
    :func:`relay_gym.sweep.local.run_local`. A task that fails inside Ray (its worker died) gives
    a ``failed`` result with Ray's message; the grid goes on."""
    if not cells:
        return
    stop_file = Path(cells[0].out) / f".relay-sweep-stop-{uuid.uuid4().hex[:12]}"
    starts_instance = not address and not require_ray().is_initialized()
    with ExitStack() as stack:
        if starts_instance:
            with commands_outlive_workers():
                ray = stack.enter_context(ray_session(address))
            stack.enter_context(RayGuard())
        else:
            ray = stack.enter_context(ray_session(address))
        remote = ray.remote(num_cpus=cpus_per_run, max_retries=0)(_task)
        todo = list(cells)
        limit = max_concurrent or len(todo) or 1
        pending: dict = {}
        try:
            while todo or pending:
                while todo and len(pending) < limit and not stop.is_set():
                    cell = todo.pop(0)
                    pending[remote.remote(cell, tools, cpus_per_run, str(stop_file))] = cell
                if stop.is_set():
                    break
                if not pending:
                    continue
                finished, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
                for ref in finished:
                    cell = pending.pop(ref)
                    result = _result(ray, ref, cell)
                    on_result(result)
                    if result.get("fatal"):  # a record could not be written: stop the sweep
                        stop.set()
        finally:
            if pending:
                stop_file.touch()
                try:
                    _cancel(ray, pending, on_result)
                finally:
                    stop_file.unlink(missing_ok=True)


def _result(ray, ref, cell: Cell) -> dict:  # noqa: ANN001 - Ray's module and ObjectRef
    try:
        return ray.get(ref)
    except (ray.exceptions.RayError, KeyboardInterrupt) as exc:
        if isinstance(exc, KeyboardInterrupt):
            raise
        err = task_error(ray, exc)
        return {"key": list(cell.key), "state": "failed", "trained": False, "evaluated": False,
                "errors": [{"phase": "ray", "rc": None, "command": [],
                            "tail": f"{type(err).__name__}: {err}"}], "seconds": {}}  # fmt: skip


def _cancel(ray, pending: dict, on_result: Callable[[dict], None]) -> None:  # noqa: ANN001
    """Wait for the tasks to stop (the stop file exists); force-cancel those that do not."""
    for ref in pending:  # those not started yet end here; running ones stop by the file
        ray.cancel(ref, force=False)
    deadline = time.monotonic() + CANCEL_WAIT_S
    while pending and time.monotonic() < deadline:
        try:
            finished, _ = ray.wait(list(pending), num_returns=len(pending), timeout=0.5)
        except KeyboardInterrupt:
            continue
        for ref in finished:
            cell = pending.pop(ref)
            try:
                on_result(ray.get(ref))
            except ray.exceptions.RayError:  # cancelled before or while it ran
                on_result({"key": list(cell.key), "state": "interrupted", "trained": False,
                           "evaluated": False, "errors": [], "seconds": {}})  # fmt: skip
    for ref in pending:
        ray.cancel(ref, force=True)
