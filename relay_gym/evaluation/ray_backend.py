"""The Ray backend of ``relay-eval`` and ``relay-sweep``: Ray, when it is installed, and a local
instance or a cluster for the length of a run.

Ray is optional (the ``relay-gym[ray]`` extra). :func:`require_ray` imports it or raises
:class:`RayUnavailable`, whose message says how to install it. :func:`ray_session` connects to the
cluster at ``address`` (``host:port`` of its head, or ``"auto"``), or starts a local instance that
it stops again when the block ends; an instance this process already started (``ray.init`` in a
test, say) is used as it is and left running. Ray's own SIGTERM handler (``sys.exit``) is replaced
by the handler that was there before ``ray.init``, so the caller's Ctrl-C / SIGTERM handling stays
in charge.

:func:`run_chunks_ray` plays evaluation chunks as Ray tasks (one CPU each) with the function
it is given (:func:`relay_gym.evaluation.runner.play_chunk_in_worker`, what a pool worker runs),
and appends each chunk's rows as it finishes; on an interruption or an error every task still
pending is cancelled before the exception goes on.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any

from tqdm import tqdm

from relay_gym.evaluation.results import ResultsFile

#: The pinned Ray of the extra (pyproject.toml).
RAY_REQUIREMENT = "ray[default]==2.60.0"
#: How to get Ray, in every error that needs it.
INSTALL_HINT = (
    f"Ray is not installed; install the extra with: pip install 'relay-gym[ray]' "
    f"(or pip install '{RAY_REQUIREMENT}')"
)


class RayUnavailable(RuntimeError):
    """Ray was asked for and is not installed (the message says how to install it)."""


def ray_installed() -> bool:
    """True when ``import ray`` works."""
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def require_ray(what: str = "--backend ray") -> ModuleType:
    """The ``ray`` module, or :class:`RayUnavailable` naming ``what`` needed it."""
    try:
        import ray
    except ImportError:
        raise RayUnavailable(f"{what}: {INSTALL_HINT}") from None
    return ray


@contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[ModuleType]:
    """Ray, initialised for the block: the cluster at ``address``, else a local instance of
    ``num_cpus`` CPUs (None: all) without the dashboard, shut down when the block ends (also on
    an exception or Ctrl-C). An instance already initialised in this process is used unchanged
    and not shut down."""
    ray = require_ray()
    if ray.is_initialized():
        yield ray
        return
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGTERM) if in_main else None
    kwargs: dict[str, Any] = {"log_to_driver": False}
    if address:
        kwargs["address"] = address
    else:
        kwargs.update(num_cpus=num_cpus, include_dashboard=False)
    try:
        ray.init(**kwargs)
    finally:
        if in_main and previous is not None:
            signal.signal(signal.SIGTERM, previous)  # Ray installs sys.exit as SIGTERM handler
    try:
        yield ray
    finally:
        ray.shutdown()


def task_error(ray: ModuleType, exc: BaseException) -> BaseException:
    """The exception a Ray task raised (without Ray's wrapper and remote traceback), if any."""
    if isinstance(exc, ray.exceptions.RayTaskError) and exc.cause is not None:
        return exc.cause
    return exc


def run_chunks_ray(
    todo: list,
    results: ResultsFile,
    bar: tqdm,
    play: Callable[[Any], list],
    workers: int = 0,
    address: str | None = None,
) -> int:
    """Play the chunks ``todo`` as Ray tasks running ``play`` (one chunk -> its rows:
    :func:`relay_gym.evaluation.runner.play_chunk_in_worker`); rows appended to ``results`` as
    tasks finish.

    ``workers`` > 0 sizes a local instance (ignored with ``address``); returns the rows written.
    A chunk's ``ValueError`` (a failing policy) is raised as it is, without Ray's wrapper; a
    task lost by Ray (its worker or node died) is a ``ValueError`` saying so.
    """
    written = 0
    with ray_session(address, num_cpus=workers or None) as ray:
        remote = ray.remote(num_cpus=1, max_retries=0)(play)
        pending = {remote.remote(chunk): chunk for chunk in todo}
        try:
            while pending:
                finished, _ = ray.wait(list(pending), num_returns=1)
                for ref in finished:
                    chunk = pending.pop(ref)
                    try:
                        rows = ray.get(ref)
                    except ray.exceptions.RayTaskError as exc:
                        raise task_error(ray, exc) from None
                    except ray.exceptions.RayError as exc:  # a worker or node lost
                        first = (str(exc).strip().splitlines() or [""])[0]
                        raise ValueError(
                            f"a Ray task playing states {int(chunk.idx[0])}.."
                            f"{int(chunk.idx[-1])} failed ({type(exc).__name__}: "
                            f"{first}); finished chunks are kept, run the same "
                            "command again to continue"
                        ) from None
                    written += results.append(rows)
                    bar.update(len(chunk.idx))
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
    return written
