"""``relay-eval``: play policies on the fixed evaluation states and report their figures.

Examples::

    relay-eval                                   # baseline, 1,000 states of K = 3, all scenarios
    relay-eval --policy baseline --scenario iso dir-jam --agents 1 3 5 --n-states 10000 --out DIR
    relay-eval --policy baseline --scenario iso --states states_K3.csv   # a state file
    relay-eval --policy passive random models/m.zip pkg.mod:make_policy --fallback baseline
    relay-eval plot paired --results DIR/results.csv --policy random   # figures: relay-eval plot

Policies are registered names (baseline, planner, passive, random), SB3 model files (``.zip``,
:func:`relay_gym.models.sb3.save_sb3_model`), TorchRL actor files (``.pt``), run folders or
entry points ``module:callable``; the baseline is played too (unless ``--no-baseline``), so every
policy is paired with it state by state. The run folder (``results.csv``, ``results_paired.csv``,
``summary.csv``, ``run.json``: docs/formats.md) is appended chunk by chunk; the same command
again skips the states already there, a run with another configuration (docs/evaluation.md) or
a second writer at once (a lock on ``DIR/relay-eval.lock``) is refused, and at the end
``results.csv`` is rewritten sorted by (scenario, K, policy, idx), so the same command gives the
same bytes whatever the workers' timing. SIGTERM stops a run as Ctrl-C does. Every policy is
built and one batch of its actions checked before any row is written; scenario and K, when not
given, are the models' own. ``--backend ray [--address ADDR]`` plays the chunks as Ray tasks
(same rows).

This module runs :mod:`relay_gym.evaluation.arguments` (parser and checks),
:mod:`relay_gym.evaluation.planning` (policies, states, jobs, the folder's identity),
:mod:`relay_gym.evaluation.runner` (chunks, the local backend) and
:mod:`relay_gym.evaluation.ray_backend` (the Ray backend).
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Iterator
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from relay_gym.core.config import RelayConfig
from relay_gym.evaluation.arguments import (  # noqa: F401  (re-exported: cli.build_parser etc.)
    DEFAULT_N_STATES,
    FALLBACK_POLICIES,
    build_parser,
    check_args,
)
from relay_gym.evaluation.fallback import fallback_name
from relay_gym.evaluation.paired import pair_with_baseline, summarize_paired, write_paired_csv
from relay_gym.evaluation.planning import (  # noqa: F401  (re-exported)
    BASELINE,
    label_recipes,
    plan,
    policy_spec,
    states_tag,
)
from relay_gym.evaluation.policies import make_policy
from relay_gym.evaluation.results import RESULTS_NAME, ResultsFile, open_run_folder, read_results
from relay_gym.evaluation.runner import Job, check_job_policy, make_chunks, run_chunks
from relay_gym.evaluation.summary import (
    format_paired_markdown,
    format_paired_table,
    write_paired_summary,
)
from relay_gym.models.atomic import write_atomically

#: Where runs go when --out is not given (relative to the working directory).
DEFAULT_OUT_ROOT = Path("eval") / "out"
#: The per-state results paired with the baseline (rewritten after every run).
PAIRED_NAME = "results_paired.csv"
SUMMARY_NAME = "summary.csv"
#: The plot sub-commands (relay_gym.evaluation.figures).
PLOT_FIGURES = ("paired", "trajectories", "histograms", "budget", "gif")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``relay-eval`` console script; returns the exit status.

    ``relay-eval plot FIGURE ...`` makes a figure (:func:`relay_gym.evaluation.plot_cli.plot_main`);
    ``relay-eval export ...`` writes marl-eval's JSON and rliable's arrays
    (:func:`relay_gym.evaluation.interop_cli.main`); anything else is an evaluation run."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "plot":
        from relay_gym.evaluation.plot_cli import plot_main

        return plot_main(argv[1:])
    if argv and argv[0] == "export":
        from relay_gym.evaluation.interop_cli import main as export_main

        return export_main(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = argv
    check_args(parser, args)
    with quiet_libraries(args.no_progress):
        return _plan_and_run(args, parser)


def _plan_and_run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    try:
        jobs, identity, request = plan(args)
        out = Path(args.out) if args.out else DEFAULT_OUT_ROOT / (
            f"{states_tag(args)}_h{args.horizon_factor:g}_{args.budget}"
        )  # fmt: skip
        for job in jobs:  # fail early, before any folder is written: build, reset, one action
            check_job_policy(job, args.policy_seed)
            if job.fallback:
                _check_fallback(job.config, args.fallback)
        results = open_run_folder(out, identity, request, request["policy_specs"])
    except (ValueError, OSError) as exc:
        parser.exit(2, f"relay-eval: error: {exc}\n")
    for note in results.notes:
        print(f"relay-eval: {note}", file=sys.stderr)
    results.recipes = label_recipes(results.policies)  # every line says how its model trained
    results.recipes.update({fallback_name(label): r for label, r in results.recipes.items()})
    try:
        return _run(args, parser, jobs, out, results)
    finally:
        results.close()


@contextlib.contextmanager
def quiet_libraries(quiet: bool) -> Iterator[None]:
    """With ``quiet`` (``--no-progress``: output for logs and scripts), no library warnings and
    no coloured log lines until the block ends: warnings ignored here and in worker processes
    (``PYTHONWARNINGS``), torchrl's and BenchMARL's loggers at ERROR, ``NO_COLOR`` set for
    libraries that honour it; everything is put back afterwards."""
    if not quiet:
        yield
        return
    loggers = [logging.getLogger(name) for name in ("torchrl", "benchmarl")]
    levels = [log.level for log in loggers]
    saved = {k: os.environ.get(k) for k in ("PYTHONWARNINGS", "NO_COLOR")}
    os.environ.update(PYTHONWARNINGS="ignore", NO_COLOR="1")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for log in loggers:
                log.setLevel(logging.ERROR)
            yield
    finally:
        for log, level in zip(loggers, levels, strict=True):
            log.setLevel(level)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that the run stops as on Ctrl-C."""


def _raise_terminated(signum: int, frame: object) -> None:
    raise _Terminated()


def _run(
    args: argparse.Namespace,
    parser: argparse.ArgumentParser,
    jobs: list[Job],
    out: Path,
    results: ResultsFile,
) -> int:
    """Play the chunks not yet in ``out`` (SIGTERM handled like Ctrl-C: finished chunks kept,
    exit status 128 + the signal), sort results.csv, write the paired results and the summary
    (with each policy's ``recipe``: how a model was trained, from its metadata)."""
    chunks = [c for job in jobs for c in make_chunks(job, args.policy_seed)]
    n_states = sum(len(job.idx) for job in jobs)
    n_rows = sum(len(job.idx) * len(job.labels()) for job in jobs)
    fallback = f", {n_rows - n_states} with the {args.fallback} fallback" if args.fallback else ""
    print(
        f"relay-eval: {len(jobs)} (scenario, K, policy) jobs, {n_rows} episodes{fallback} -> {out}",
        flush=True,
    )
    t0 = time.perf_counter()
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if in_main_thread else None
    try:
        written = run_chunks(
            chunks,
            results,
            workers=args.workers,
            progress=not args.no_progress,
            backend=args.backend,
            address=args.address,
        )
    except KeyboardInterrupt as exc:
        name = "SIGTERM" if isinstance(exc, _Terminated) else "interrupted"
        print(
            f"\nrelay-eval: interrupted ({name}); finished chunks are in {out / RESULTS_NAME}. "
            "Run the same command again to continue.",
            file=sys.stderr,
        )
        return 128 + (signal.SIGTERM if isinstance(exc, _Terminated) else signal.SIGINT)
    except ValueError as exc:
        parser.exit(2, f"relay-eval: error: {exc}\n")
    except BrokenProcessPool as exc:  # a worker killed (out of memory, a policy calling exit)
        parser.exit(2, f"relay-eval: error: a worker process ended unexpectedly ({exc}); "
                    f"finished chunks are in {out / RESULTS_NAME}. Run the same command again "
                    "to continue.\n")  # fmt: skip
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)
    elapsed = time.perf_counter() - t0
    results.write_sorted()  # the same bytes whatever order the chunks finished in
    table = read_results(out / RESULTS_NAME)
    recipes = results.recipes
    _write_paired(out / PAIRED_NAME, table, recipes)
    groups = [(j.scenario, j.config.n_agents, label, j.idx) for j in jobs for label in j.labels()]
    rows = summarize_paired(
        table, groups, baseline=BASELINE, n_resamples=args.bootstrap, seed=args.bootstrap_seed
    )
    for row in rows:
        row["recipe"] = recipes.get(row["policy"], "")
    write_paired_summary(out / SUMMARY_NAME, rows)
    print(format_paired_table(rows))
    if args.markdown:
        print(format_paired_markdown(rows))
    print(
        f"relay-eval: played {written} episodes in {elapsed:.1f} s "
        f"({n_rows - written} already in the folder). Results: {out / RESULTS_NAME}, paired "
        f"with the baseline: {out / PAIRED_NAME}, summary: {out / SUMMARY_NAME}"
    )
    return 0


def _check_fallback(config: RelayConfig, name: str = BASELINE) -> None:
    """``ValueError`` unless the fallback policy ``name`` can be played in ``config``'s game."""
    if config.noise_pos > 0 or config.noise_phi > 0:
        raise ValueError(
            f"--fallback: the game has transition noise (noise_pos={config.noise_pos}, "
            f"noise_phi={config.noise_phi}); the fallback replays a deterministic game"
        )
    make_policy(name, config)


def _write_paired(path: Path, table: dict, recipes: dict[str, str]) -> None:
    """Every results line of the folder with the baseline's figures for the same state, the
    differences (:func:`relay_gym.evaluation.paired.pair_with_baseline`) and the policy's
    recipe; replaces ``path`` atomically."""
    paired = pair_with_baseline(table, BASELINE)
    write_atomically(path, lambda tmp: write_paired_csv(tmp, paired, recipes))


if __name__ == "__main__":
    sys.exit(main())
