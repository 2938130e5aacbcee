"""Play policies on state sets in chunks: the work of a ``relay-eval`` run.

A run is a list of :class:`Job` (one scenario, K and policy on one state set). Each job's states
are cut into chunks of :data:`CHUNK_SIZE` consecutive states, fixed by position in the set (so a
resumed run plays exactly the chunks an uninterrupted one would, and a stochastic policy draws
the same actions). A chunk is one :func:`relay_gym.core.rollout.rollout`; its rows are appended
to the results file as soon as it ends (an interrupted run loses at most the chunks in flight),
and a chunk whose states are all in the file is skipped. A chunk's policy is made in the process
that plays it (:func:`relay_gym.evaluation.entry_points.resolve_policy`); with ``fallback`` it is
played by :func:`relay_gym.evaluation.fallback.fallback_rows`: two rows per state, under the
policy's label and under ``<label>+fallback``.

Before any chunk, :func:`check_job_policy` builds each job's policy and validates one batch of
its actions (shape, dtype, finiteness) on the job's first states; any failure of a policy (built,
reset or played) becomes a ``ValueError`` naming the policy, the game and the phase
(:func:`policy_error`), never a traceback. Workers ignore SIGINT and SIGTERM (the main process
stops the pool) and end within :data:`PARENT_POLL_S` seconds of their parent's death, a SIGKILL
too. Backends (:data:`BACKENDS`): ``local`` (this process or its process pool) and ``ray`` (a Ray
task per chunk: :mod:`relay_gym.evaluation.ray_backend`); the rows do not depend on where a chunk
was played (the same function, one torch thread in every worker).
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import InitialStates
from relay_gym.core.rollout import rollout
from relay_gym.evaluation.entry_points import resolve_policy
from relay_gym.evaluation.fallback import fallback_name, fallback_rows
from relay_gym.evaluation.results import Key, ResultsFile, format_rows

#: Where chunks can be played (``run_chunks(backend=...)``).
BACKENDS = ("local", "ray")
#: States per chunk (one batched rollout).
CHUNK_SIZE = 500
#: Below this many states to play, ``workers=0`` (auto) plays in this process.
POOL_THRESHOLD = 4 * CHUNK_SIZE
#: States on which a policy's first batch of actions is checked before the run.
CHECK_STATES = 4
#: How often (seconds) a worker checks that its parent is still alive.
PARENT_POLL_S = 0.5


@dataclass(frozen=True)
class Job:
    """One policy on one state set in one game (config fixes K and the scenario).

    ``policy`` is the label written to the results; ``source`` the name the policy is made from
    (default: the label; e.g. a model file's absolute path). ``deterministic`` applies to SB3
    models; ``fallback`` (the name of a registered fallback policy, e.g. ``"baseline"`` or
    ``"planner"``; True means the baseline, ""/False none) adds the ``<label>+fallback`` rows."""

    config: RelayConfig
    policy: str
    idx: np.ndarray  # (n,) state indices, unique
    states: InitialStates  # n states, in the order of idx
    deterministic: bool = True
    fallback: bool | str = False
    source: str | None = None

    def labels(self) -> list[str]:
        """The policy labels this job writes (its own, and its fallback label)."""
        return [self.policy, fallback_name(self.policy)] if self.fallback else [self.policy]

    @property
    def scenario(self) -> str:
        return self.config.scenario


@dataclass(frozen=True)
class Chunk(Job):
    """A slice of a job: the job's fields with its ``idx`` and ``states`` cut to the slice, and
    the seed of the slice's stochastic policy (picklable for the process pool)."""

    policy_seed: int = 0

    @classmethod
    def of(cls, job: Job, part: slice, policy_seed: int) -> Chunk:
        """The chunk of ``job``'s states at positions ``part``."""
        values = {f.name: getattr(job, f.name) for f in dataclasses.fields(Job)}
        values.update(idx=job.idx[part], states=job.states.subset(part))
        return cls(**values, policy_seed=policy_seed)

    def keys(self) -> list[Key]:
        """The result keys the chunk writes (with ``fallback``: also the fallback label's)."""
        K, s = self.config.n_agents, self.config.scenario
        return [(s, K, p, int(i)) for p in self.labels() for i in self.idx]


def chunk_seed(policy_seed: int, scenario: str, K: int, first_idx: int) -> int:
    """The seed a stochastic policy gets for the chunk starting at state ``first_idx``."""
    scenario_id = list(SCENARIOS).index(scenario)
    seq = np.random.SeedSequence([policy_seed, K, scenario_id, first_idx])
    return int(seq.generate_state(1, dtype=np.uint32)[0])


def make_chunks(job: Job, policy_seed: int, chunk_size: int = CHUNK_SIZE) -> list[Chunk]:
    """The job's fixed chunks (consecutive positions of its state set)."""
    chunks = []
    for start in range(0, len(job.idx), chunk_size):
        seed = chunk_seed(policy_seed, job.scenario, job.config.n_agents, int(job.idx[start]))
        chunks.append(Chunk.of(job, slice(start, start + chunk_size), seed))
    return chunks


def policy_error(label: str, config: RelayConfig, phase: str, exc: BaseException) -> ValueError:
    """One line naming the policy, its game and the phase that failed, with the cause (the
    first line of its message)."""
    lines = [line for line in str(exc).splitlines() if line.strip()] or [""]
    cause = lines[0] + (" ..." if len(lines) > 1 else "")
    if not isinstance(exc, ValueError):
        cause = f"{type(exc).__name__}: {cause}"
    return ValueError(
        f"policy {label!r} ({config.scenario}, K={config.n_agents}): {phase} failed: {cause}"
    )


def _build(label: str, source: str, config: RelayConfig, seed: int, deterministic: bool):
    try:
        return resolve_policy(source, config, seed, deterministic=deterministic)
    except Exception as exc:
        raise policy_error(label, config, "building it", exc) from None


def check_job_policy(job: Job, policy_seed: int) -> None:
    """Build the job's policy and play one step's decision on its first states.

    ``ValueError`` (:func:`policy_error`) when the policy cannot be built, its ``reset_batch``
    or ``act_batch`` raises, or its actions have the wrong shape or dtype or are not finite."""
    label, config = job.policy, job.config
    policy = _build(label, job.source or label, config, policy_seed, job.deterministic)
    m = min(CHECK_STATES, len(job.states))
    engine = RelayEngine(config, m)
    engine.reset(job.states.subset(slice(0, m)))
    try:
        policy.reset_batch(engine, np.arange(m))
    except Exception as exc:
        raise policy_error(label, config, "reset_batch", exc) from None
    try:
        actions = policy.act_batch(engine)
    except Exception as exc:
        raise policy_error(label, config, "act_batch", exc) from None
    try:
        ActionDecoder(config, policy.action_type, name="its first actions").decode(actions, m)
    except ValueError as exc:
        phase = f"checking its {policy.action_type} actions"
        raise policy_error(label, config, phase, exc) from None


def play_chunk(chunk: Chunk) -> list[tuple[Key, str]]:
    """Play the chunk's policy from each of its states; (key, CSV line) per state and label.

    A failure of the policy is a ``ValueError`` naming it and the states (:func:`policy_error`).
    """
    config = chunk.config
    policy = _build(chunk.policy, chunk.source or chunk.policy, config, chunk.policy_seed,
                    chunk.deterministic)  # fmt: skip
    if _IN_WORKER and "torch" in sys.modules:  # one thread per worker: the pool fills the cores
        sys.modules["torch"].set_num_threads(1)
    try:
        if chunk.fallback:
            name = chunk.fallback if isinstance(chunk.fallback, str) else "baseline"
            return fallback_rows(chunk.policy, policy, config, chunk.idx, chunk.states, name)
        metrics = rollout(policy, config, chunk.states)
    except Exception as exc:
        phase = f"while playing states {int(chunk.idx[0])}..{int(chunk.idx[-1])}"
        raise policy_error(chunk.policy, config, phase, exc) from None
    return format_rows(
        config.scenario,
        config.n_agents,
        chunk.policy,
        chunk.idx,
        chunk.states.R,
        metrics,
    )


def resolve_workers(workers: int, n_to_play: int) -> int:
    """Worker processes for ``n_to_play`` states: ``workers`` if > 0, else auto (1 for small
    runs, else up to 2, the cores of the project's reference machine)."""
    if workers > 0:
        return workers
    if n_to_play < POOL_THRESHOLD:
        return 1
    return max(1, min(2, os.cpu_count() or 1))


def run_chunks(
    chunks: list[Chunk],
    results: ResultsFile,
    workers: int = 0,
    progress: bool = True,
    backend: str = "local",
    address: str | None = None,
) -> int:
    """Play every chunk with a state not yet in ``results``; append rows as chunks finish.

    ``backend`` is ``"local"`` (``workers`` processes, 0 = auto) or ``"ray"`` (Ray tasks on the
    cluster at ``address``, or on a local Ray instance of ``workers`` CPUs, 0 = all; an instance
    already started by ``ray.init`` in this process is used as it is). Returns the number of rows
    written. On an interruption (Ctrl-C or an error) every chunk finished so far is already in the
    file; the exception is re-raised.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend: got {backend!r}; allowed: {', '.join(BACKENDS)}")
    todo = [c for c in chunks if any(k not in results.done for k in c.keys())]
    n_total = sum(len(c.idx) for c in chunks)
    n_todo = sum(len(c.idx) for c in todo)
    if backend == "local":
        workers = resolve_workers(workers, n_todo)
    bar = tqdm(
        total=n_total, initial=n_total - n_todo, unit="state", disable=not progress, smoothing=0.1
    )
    written = 0
    try:
        if backend == "ray":
            from relay_gym.evaluation.ray_backend import run_chunks_ray

            written = run_chunks_ray(
                todo, results, bar, play_chunk_in_worker, workers=workers, address=address
            )
        elif workers == 1 or len(todo) <= 1:
            for chunk in todo:
                written += results.append(play_chunk(chunk))
                bar.update(len(chunk.idx))
        else:
            written = _run_pool(todo, results, workers, bar)
    finally:
        bar.close()
    return written


def _run_pool(todo: list[Chunk], results: ResultsFile, workers: int, bar: tqdm) -> int:
    written = 0
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=context,
        initializer=_init_worker,
        initargs=(os.getpid(),),
    )
    try:
        pending = {pool.submit(play_chunk, c): c for c in todo}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                chunk = pending.pop(future)
                written += results.append(future.result())
                bar.update(len(chunk.idx))
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return written


#: True in the pool's worker processes (and in Ray workers that played a chunk).
_IN_WORKER = False


def play_chunk_in_worker(chunk: Chunk) -> list[tuple[Key, str]]:
    """:func:`play_chunk` as a worker of another process plays it (one torch thread): the
    function a Ray task runs."""
    global _IN_WORKER
    _IN_WORKER = True
    return play_chunk(chunk)


def _init_worker(parent_pid: int) -> None:
    """Workers leave Ctrl-C and SIGTERM to the main process, which stops the run cleanly, and
    end by themselves when the main process is gone (:func:`_exit_with_parent`)."""
    global _IN_WORKER
    _IN_WORKER = True
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(parent_pid,), daemon=True).start()


def _exit_with_parent(parent_pid: int) -> None:
    """Poll the parent; when this process has been re-parented (the parent died, even by
    SIGKILL, and can no longer collect results), exit at once without cleanup."""
    while os.getppid() == parent_pid:
        time.sleep(PARENT_POLL_S)
    os._exit(1)
