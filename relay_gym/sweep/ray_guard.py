"""The guard of a local Ray instance a sweep starts: when the sweep's driver dies without shutting
Ray down (SIGKILL, the out-of-memory killer), no Ray process outlives it and the cells' trainings
stop with a checkpoint.

Two parts, used by :func:`relay_gym.sweep.ray_scheduler.run_ray` when it starts the instance
itself (not with ``--address``):

* :func:`commands_outlive_workers`: while ``ray.init`` starts the instance, the environment the
  Ray processes inherit has ``RAY_kill_child_processes_on_worker_exit=false``, so a worker that
  ends (its driver gone) does not SIGKILL the cell's command. The command then gets SIGTERM from
  the kernel (``PR_SET_PDEATHSIG``, :mod:`relay_gym.sweep.execute`): relay-train writes its
  checkpoint and status ``interrupted``, and the next sweep resumes it.
* :class:`RayGuard`: a small process of its own session (this file, run by the same Python)
  to which the driver sends, over a pipe, the processes of the instance it started (its
  descendants right after ``ray.init``: pid and start time). When the pipe closes without a
  ``done`` line (the driver died), the guard waits :data:`GRACE_S` seconds for Ray to end them
  itself, sends SIGTERM to those still there (the same pid and start time: never another
  process that got the pid since), and SIGKILL after :data:`KILL_AFTER_S` more. A sweep that
  ends normally sends ``done`` and the guard exits without touching anything.

This module imports nothing of relay-gym (the guard runs as a plain script).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager

#: Seconds the guard leaves Ray to end its processes after the driver died.
GRACE_S = 3.0
#: Seconds between the guard's SIGTERM and its SIGKILL.
KILL_AFTER_S = 10.0
#: The Ray setting that makes a worker SIGKILL its child processes when it exits.
KILL_CHILDREN_ENV = "RAY_kill_child_processes_on_worker_exit"


@contextmanager
def commands_outlive_workers() -> Iterator[None]:
    """:data:`KILL_CHILDREN_ENV` false in this process's environment for the block (the Ray
    processes ``ray.init`` starts inherit it); the old value afterwards."""
    old = os.environ.get(KILL_CHILDREN_ENV)
    os.environ[KILL_CHILDREN_ENV] = "false"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(KILL_CHILDREN_ENV, None)
        else:
            os.environ[KILL_CHILDREN_ENV] = old


def _stat(pid: int) -> tuple[int, str] | None:
    """(parent pid, start time in clock ticks) of ``pid`` from /proc, None when it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            text = fh.read()
    except OSError:
        return None
    fields = text[text.rfind(")") + 2 :].split()  # after "pid (comm) ": state, ppid, ...
    return int(fields[1]), fields[19]


def descendants(root: int) -> dict[int, str]:
    """The processes below ``root`` (pid -> start time), from /proc (empty without it)."""
    parents: dict[int, list[int]] = {}
    starts: dict[int, str] = {}
    try:
        names = os.listdir("/proc")
    except OSError:
        return {}
    for name in names:
        if name.isdigit() and (st := _stat(int(name))) is not None:
            parents.setdefault(st[0], []).append(int(name))
            starts[int(name)] = st[1]
    found: dict[int, str] = {}
    todo = list(parents.get(root, []))
    while todo:
        pid = todo.pop()
        if pid not in found:
            found[pid] = starts[pid]
            todo += parents.get(pid, [])
    return found


class RayGuard:
    """The guard process of the Ray instance this driver started (module docstring)."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen | None = None

    def __enter__(self) -> RayGuard:
        if not os.path.isdir("/proc"):
            return self
        self.proc = subprocess.Popen(
            [sys.executable, os.path.abspath(__file__)],
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
            text=True,
        )
        watched = descendants(os.getpid())
        watched.pop(self.proc.pid, None)
        self.proc.stdin.write("".join(f"{pid} {start}\n" for pid, start in watched.items()))
        self.proc.stdin.flush()
        return self

    def __exit__(self, *exc: object) -> None:
        if self.proc is None:
            return
        try:
            self.proc.stdin.write("done\n")
            self.proc.stdin.close()
            self.proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()


def _alive(watched: dict[int, str]) -> dict[int, str]:
    return {pid: start for pid, start in watched.items()
            if (st := _stat(pid)) is not None and st[1] == start}  # fmt: skip


def _signal_all(watched: dict[int, str], sig: int) -> None:
    for pid in _alive(watched):
        try:
            os.kill(pid, sig)
        except OSError:
            pass


def guard(lines: Iterator[str]) -> int:
    """The guard's loop over the driver's lines (module docstring); its exit status."""
    watched: dict[int, str] = {}
    for line in lines:
        if line.strip() == "done":
            return 0
        pid, start = line.split()
        watched[int(pid)] = start
    time.sleep(GRACE_S)  # the driver died: Ray ends most of its processes by itself
    _signal_all(watched, signal.SIGTERM)
    deadline = time.monotonic() + KILL_AFTER_S
    while _alive(watched) and time.monotonic() < deadline:
        time.sleep(0.2)
    _signal_all(watched, signal.SIGKILL)
    return 0


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C at the terminal is the driver's
    sys.exit(guard(iter(sys.stdin)))
