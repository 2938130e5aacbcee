"""Running one cell: relay-train (new, resumed or started again), then relay-eval, as subprocesses.

:func:`run_cell` is what every scheduler calls, in a thread of the sweep (local backend) or in a
Ray task (ray backend). It reads how far the cell got (:func:`relay_gym.sweep.cell_state.progress`),
runs the commands still needed, and on a failure tries the whole cell once more (which resumes
from the run's checkpoints). It never raises for a failing cell: the result says ``failed`` and
the cell's record keeps each error (the command, its exit status and the end of its output).

Record ``OUT/<name>/<scenario>/<K>/<seed>.cell.json``::

    {"cell": {...}, "state": "finished" | "failed" | "interrupted" | "running",
     "launches": [{"phase": "train" | "eval", "command": [...], "rc": 0, "seconds": 12.3,
                   "started": "2026-...Z"}, ...],           # every command, all sweeps
     "attempts": 1,                                         # of the latest sweep
     "errors": [{"phase": ..., "rc": ..., "tail": "..."}],  # failures of the latest sweep
     "seconds": {"train": .., "eval": .., "cell": ..}}      # this sweep's wall times

A launch is recorded (``rc`` null) before its command starts, and completed when it ends, so a
sweep killed by SIGKILL leaves the launch that was in flight in the record; the next sweep marks
such a launch ``"lost": true``. Every record is written atomically
(:func:`relay_gym.sweep.records.write_json`); a record that cannot be written (a full disk)
stops the cell before its next command, and the result's ``fatal`` says why in one line (the
scheduler then stops the sweep). A cell whose files are wrong in a way the sweep will not guess
about (``broken``, :func:`relay_gym.sweep.cell_state.inspect`) fails at once with that one line, not
retried.

Stopping: the local scheduler sets ``stop`` and calls :meth:`Processes.terminate_all`, the Ray
scheduler creates the sweep's stop file (each task polls it), which sends SIGTERM to each
running command (relay-train writes a checkpoint and exits; relay-eval keeps its
finished chunks), then SIGKILL after :data:`STOP_GRACE_S` seconds. A cell stopped that way is
``interrupted``, not failed, and the next sweep continues it. The commands run in their own
session (a Ctrl-C at the terminal reaches the sweep only, which stops them once) and, on Linux,
get SIGTERM when the thread that started them dies (``PR_SET_PDEATHSIG``), so a sweep or Ray
worker killed with SIGKILL leaves no training behind.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path

from relay_gym.sweep.cell_state import inspect, progress, read_record
from relay_gym.sweep.cells import Cell, eval_command, train_command
from relay_gym.sweep.records import RecordError, describe_os_error, write_json

#: Seconds a command gets to exit after SIGTERM before it is killed.
STOP_GRACE_S = 120.0
#: Attempts per cell and sweep (the second resumes from the first's checkpoints).
ATTEMPTS = 2
#: Lines of a failed command's output kept in the record.
ERROR_TAIL_LINES = 30
#: How often (seconds) a waiting cell looks at the stop flag.
POLL_S = 0.2

#: program name -> the argv prefix that runs it (see :func:`default_tools`).
Tools = Mapping[str, list[str]]


def default_tools() -> dict[str, list[str]]:
    """relay-train and relay-eval as installed beside this Python (else found on PATH)."""
    tools = {}
    for name in ("relay-train", "relay-eval"):
        here = Path(sys.executable).parent / name
        found = str(here) if here.is_file() else shutil.which(name)
        if found is None:
            raise FileNotFoundError(f"{name} is not installed beside {sys.executable} or on PATH")
        tools[name] = [found]
    return tools


def _pdeathsig() -> Callable[[], None] | None:
    """A ``preexec_fn`` asking Linux for SIGTERM when the spawning thread dies (None elsewhere)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    pr_set_pdeathsig = 1

    def preexec() -> None:
        prctl(pr_set_pdeathsig, int(signal.SIGTERM), 0, 0, 0)

    return preexec


_PREEXEC = _pdeathsig()


class Processes:
    """The commands running now (for the scheduler to stop them)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._procs: set[subprocess.Popen] = set()

    def add(self, proc: subprocess.Popen) -> None:
        with self._lock:
            self._procs.add(proc)

    def discard(self, proc: subprocess.Popen) -> None:
        with self._lock:
            self._procs.discard(proc)

    def terminate_all(self) -> None:
        """SIGTERM to every running command (each cell's thread waits for its own)."""
        with self._lock:
            procs = list(self._procs)
        for proc in procs:
            _terminate(proc)


def _terminate(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            proc.terminate()
        except ProcessLookupError:
            pass


def _wait(proc: subprocess.Popen, stop: threading.Event, stop_file: str | None) -> int:
    """Wait for ``proc``; once ``stop`` is set or ``stop_file`` exists, SIGTERM it and SIGKILL
    after the grace time. A KeyboardInterrupt here (a cancelled Ray task) stops it the same way."""
    stopped_at = None
    while True:
        try:
            rc = proc.wait(timeout=POLL_S)
            return rc
        except subprocess.TimeoutExpired:
            pass
        except KeyboardInterrupt:
            stop.set()
        if stop_file and not stop.is_set() and os.path.exists(stop_file):
            stop.set()
        if stop.is_set():
            if stopped_at is None:
                stopped_at = time.monotonic()
                _terminate(proc)
            elif time.monotonic() - stopped_at > STOP_GRACE_S:
                proc.kill()


def _tail(path: Path, start: int) -> str:
    try:
        with open(path, "rb") as fh:
            fh.seek(start)
            text = fh.read().decode(errors="replace")
    except OSError:
        return ""
    return "\n".join(text.splitlines()[-ERROR_TAIL_LINES:])


class CellRunner:
    """Runs one cell's commands and keeps its record (:func:`run_cell`)."""

    def __init__(
        self,
        cell: Cell,
        tools: Tools,
        cpus: int,
        stop: threading.Event,
        processes: Processes | None,
        stop_file: str | None = None,
    ) -> None:
        self.cell, self.tools, self.cpus, self.stop = cell, tools, cpus, stop
        self.processes, self.stop_file = processes, stop_file
        self.record = read_record(cell)
        self.record.update(cell=cell.as_dict(), errors=[], seconds={}, attempts=0)
        self.record.setdefault("launches", [])
        for launch in self.record["launches"]:  # in flight when an earlier sweep was killed
            if launch.get("rc") is None and "seconds" not in launch:
                launch["lost"] = True
        self.env = dict(os.environ)
        for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
            self.env[var] = str(cpus)

    def save(self, state: str) -> None:
        """Write the record with ``state`` (:class:`RecordError` when it cannot be written)."""
        self.record["state"] = state
        write_json(self.cell.record_path, self.record)

    def launch(self, phase: str, command: list[str], cwd: Path) -> int:
        """Run ``command`` (its program from the tools) with its output appended to the log."""
        argv = [*self.tools[command[0]], *command[1:]]
        log = self.cell.log_path
        log.parent.mkdir(parents=True, exist_ok=True)
        started = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        entry = {"phase": phase, "command": command, "rc": None, "started": started}
        self.record["launches"].append(entry)
        self.save("running")  # the launch is on record before its command starts
        with open(log, "ab") as fh:
            fh.write(f"\n=== {started} {phase}: {' '.join(command)}\n".encode())
            fh.flush()
            start = fh.tell()
            t0 = time.perf_counter()
            proc = subprocess.Popen(
                argv,
                cwd=cwd,
                env=self.env,
                stdout=fh,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                start_new_session=True,
                preexec_fn=_PREEXEC,
            )
            if self.processes is not None:
                self.processes.add(proc)
            try:
                rc = _wait(proc, self.stop, self.stop_file)
            finally:
                if self.processes is not None:
                    self.processes.discard(proc)
        seconds = time.perf_counter() - t0
        sec = self.record["seconds"]
        sec[phase] = sec.get(phase, 0.0) + seconds
        entry.update(rc=rc, seconds=round(seconds, 3))
        if rc != 0 and not self.stop.is_set():
            self.record["errors"].append(
                {"phase": phase, "rc": rc, "command": command, "tail": _tail(log, start)}
            )
        self.save("running")
        return rc

    def _set_aside(self, path: Path, tag: str) -> None:
        """Move ``path`` to ``<seed>.<tag>-<n>`` beside the run folder (kept, never deleted)."""
        run = self.cell.run_dir
        n = 1
        while run.with_name(f"{run.name}.{tag}-{n}").exists():
            n += 1
        path.rename(run.with_name(f"{run.name}.{tag}-{n}"))

    def _restart(self) -> None:
        """A run folder without a checkpoint: relay-train replaces its own run's files itself;
        a folder of other files is moved aside first (relay-train would refuse it)."""
        from relay_gym.training.run import RunFolder

        try:
            RunFolder(self.cell.run_dir).check_new()
        except ValueError:
            self._set_aside(self.cell.run_dir, "abandoned")

    def attempt(self) -> bool:
        """One pass over what the cell still needs; True when it is finished.
        :class:`CellBroken` for a cell whose files the sweep will not guess about."""
        cell = self.cell
        found = inspect(cell)
        state = found.state
        if state == "broken":
            raise CellBroken(found.reason)
        if state == "reevaluate":
            self.record["notes"] = [*self.record.get("notes", []),
                                    f"evaluation set aside: {found.reason}"]  # fmt: skip
            self._set_aside(cell.eval_dir, "eval-aside")
            state = "evaluate"
        if state == "restart":
            self._restart()
            state = "new"
        if state in ("new", "resume"):
            rc = self.launch("train", train_command(cell, resume=state == "resume"), Path(cell.out))
            if rc != 0 or self.stop.is_set():
                return False
            state = progress(cell)
            if state == "reevaluate":  # an old evaluation of a model trained again
                self._set_aside(cell.eval_dir, "eval-aside")
                state = "evaluate"
            if state not in ("evaluate", "finished"):  # exit status 0 without a finished run
                self.record["errors"].append(
                    {
                        "phase": "train",
                        "rc": rc,
                        "command": [],
                        "tail": f"relay-train exited 0 but the run is {state!r}, not finished",
                    }
                )
                return False
        if state == "evaluate":
            rc = self.launch("eval", eval_command(cell, self.cpus), Path(cell.out))
            if rc != 0 or self.stop.is_set():
                return False
        after = inspect(cell)
        if after.state != "finished" and not self.stop.is_set():
            self.record["errors"].append({"phase": "check", "rc": None, "command": [],
                                          "tail": after.reason or f"the cell is {after.state!r} "
                                          "after its commands, not finished"})  # fmt: skip
        return after.state == "finished"


class CellBroken(Exception):
    """A cell's files are wrong in a way the sweep does not guess about (one line)."""


def run_cell(
    cell: Cell,
    tools: Tools | None = None,
    cpus: int = 1,
    stop: threading.Event | None = None,
    processes: Processes | None = None,
    stop_file: str | None = None,
) -> dict:
    """Bring ``cell`` to ``finished`` (module docstring); never raises for a failing command.

    ``stop`` (this process) or the existence of ``stop_file`` (any process that sees the path:
    how a Ray driver stops its tasks on other nodes) stop the cell's running command.

    Returns ``{"key", "state", "trained", "evaluated", "attempts", "retried", "errors",
    "seconds"}`` and, when a record could not be written, ``"fatal"`` (one line; the state is
    then ``interrupted``): ``state`` one of finished, failed, interrupted; ``trained`` /
    ``evaluated`` whether relay-train / relay-eval ran; ``attempts`` the passes this call made
    (``retried``: more than one); ``seconds`` the wall time of the commands and of the whole call.
    """
    t0 = time.perf_counter()
    stop = stop if stop is not None else threading.Event()
    if stop_file and os.path.exists(stop_file):
        stop.set()
    runner = CellRunner(cell, tools or default_tools(), cpus, stop, processes, stop_file)
    n_before = len(runner.record["launches"])
    fatal = None
    try:
        state = _run_attempts(runner, stop, stop_file)
    except RecordError as exc:  # not the cell's fault: it stops as if the sweep were stopped
        state, fatal = "interrupted", str(exc)
        runner.record["errors"].append({"phase": "record", "rc": None, "command": [],
                                        "tail": fatal})  # fmt: skip
    phases = [launch["phase"] for launch in runner.record["launches"][n_before:]]
    result = {
        "key": list(cell.key),
        "state": state,
        "trained": "train" in phases,
        "evaluated": "eval" in phases,
        "attempts": runner.record.get("attempts", 0),
        "retried": runner.record.get("attempts", 0) > 1,
        "errors": runner.record["errors"],
        "seconds": {**runner.record["seconds"], "cell": time.perf_counter() - t0},
    }
    if fatal is not None:
        result["fatal"] = fatal
    return result


def _run_attempts(runner: CellRunner, stop: threading.Event, stop_file: str | None) -> str:
    """The attempts of :func:`run_cell`; the cell's final state (its record saved)."""
    t0 = time.perf_counter()
    cell = runner.cell
    if progress(cell) == "finished":
        return "finished"
    runner.save("running")
    state = "failed"
    for _ in range(ATTEMPTS):
        if stop.is_set() or (stop_file and os.path.exists(stop_file)):
            stop.set()
            break
        runner.record["attempts"] += 1
        try:
            ok = runner.attempt()
        except RecordError:
            raise
        except CellBroken as exc:
            runner.record["errors"].append({"phase": "check", "rc": None, "command": [],
                                            "tail": str(exc)})  # fmt: skip
            break  # the same files give the same answer: no second attempt
        except OSError as exc:  # a program that cannot start, a folder that cannot be made
            runner.record["errors"].append(
                {
                    "phase": "start",
                    "rc": None,
                    "command": [],
                    "tail": f"{type(exc).__name__}: {describe_os_error(exc)}"
                    + (f": {exc.filename}" if exc.filename else ""),
                }
            )
            ok = False
        if ok:
            state = "finished"
            break
    if state != "finished" and stop.is_set():
        state = "interrupted"
    runner.record["seconds"]["cell"] = time.perf_counter() - t0
    runner.save(state)
    return state
