"""``relay-eval``: play policies on the fixed evaluation states and report their figures.

Examples::

    relay-eval                                   # baseline, 1,000 states of K = 3, all scenarios
    relay-eval --policy baseline --scenario iso dir-jam --agents 1 3 5 --n-states 10000 --out DIR
    relay-eval --policy baseline --scenario iso --states shared/reference/states_K3_first500.csv
    relay-eval --policy passive random models/m.zip pkg.mod:make_policy --fallback baseline
    relay-eval --policy planner --agents 1 3 5 7 9 --n-states 10000 --no-baseline
    relay-eval plot paired --results DIR/results.csv --policy random   # figures: relay-eval plot

Policies are registered names (baseline, planner, passive, random), SB3 model files (``.zip``
with the metadata of :func:`relay_gym.evaluation.sb3_models.save_sb3_model` beside them) or
Python entry points ``module:callable``. The baseline is always played too (unless
``--no-baseline``), so that every policy is paired with it state by state.

A run folder ``DIR`` holds ``results.csv`` (one line per played state and policy label, appended
chunk by chunk), ``results_paired.csv`` (the same lines with the baseline's figures for the same
state and the differences), ``summary.csv`` (one line per (scenario, K, policy) of this
invocation, with bootstrap intervals) and ``run.json`` (the run's configuration, what each policy
label stands for, and the commands that wrote the folder). A run that is cut off and started again
with the same command skips the states already in ``results.csv``; more scenarios, K, policies or
states can be added to a folder later, but a run with another state source, horizon factor,
budget, game parameters, ``--stochastic`` or ``--fallback`` setting, or a policy label that now
stands for another model file, is refused (use another ``--out``). So is a second run on a
folder another run is writing to, at once (a lock on ``DIR/relay-eval.lock``). When a run ends,
``results.csv`` is rewritten sorted by (scenario, K, policy, idx), so the same command gives the
same bytes whatever the workers' timing. SIGTERM stops a run as Ctrl-C does. Every policy is
built and one batch of its actions checked before any row is written.
"""

from __future__ import annotations

import argparse
import hashlib
import signal
import sys
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict
from pathlib import Path

from relay_gym.baseline.derived_budget import resolve_budget
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.evaluation.entry_points import is_entry_point, policy_kind
from relay_gym.evaluation.options import add_game_options
from relay_gym.evaluation.policies import make_policy, policy_descriptions, policy_names
from relay_gym.evaluation.results import RESULTS_NAME, ResultsFile, open_run_folder, read_results
from relay_gym.evaluation.runner import CHUNK_SIZE, Job, check_job_policy, make_chunks, run_chunks
from relay_gym.evaluation.sb3_models import meta_path, model_path
from relay_gym.evaluation.states import (
    EVAL_BASE_SEED,
    EVAL_SET_SIZE,
    check_state_file,
    evaluation_states,
    load_states,
)
from relay_gym.evaluation.stats import (
    BOOTSTRAP_SEED,
    N_RESAMPLES,
    pair_with_baseline,
    summarize_paired,
    write_paired_csv,
)
from relay_gym.evaluation.summary import (
    format_paired_markdown,
    format_paired_table,
    write_paired_summary,
)

#: Where runs go when --out is not given (relative to the working directory).
DEFAULT_OUT_ROOT = Path("eval") / "out"
#: --n-states when not given: enough for a quick look in under a minute.
DEFAULT_N_STATES = 1000
#: Game parameters fixed for the whole run folder (the rest of RelayConfig is per job).
_PER_JOB_FIELDS = ("n_agents", "directional", "jammer", "horizon_factor", "budget")
#: The per-state results paired with the baseline (rewritten after every run).
PAIRED_NAME = "results_paired.csv"
SUMMARY_NAME = "summary.csv"
#: The policy every other one is paired with.
BASELINE = "baseline"
#: Policies that can take over as --fallback (they deliver from any mid-game state).
FALLBACK_POLICIES = ("baseline", "planner")
#: The plot sub-commands (relay_gym.evaluation.figures).
PLOT_FIGURES = ("paired", "trajectories", "histograms", "budget", "gif")


def build_parser() -> argparse.ArgumentParser:
    policies = "; ".join(f"{k}: {v}" for k, v in policy_descriptions().items())
    parser = argparse.ArgumentParser(
        prog="relay-eval",
        description=(
            "Play policies on fixed initial states of the relay game (every state through the "
            "batched engine) and write per-state results and a summary per (scenario, K, "
            "policy). With no arguments: the baseline on the first 1,000 fixed states of K = 3 "
            "in all four scenarios, into eval/out/."
        ),
        epilog=(
            "States: by default the fixed evaluation sets of relay_gym.evaluation.states "
            "(10,000 per K "
            f"from seed {EVAL_BASE_SEED}; --n-states n takes the first n of them). Outputs in "
            "--out: results.csv (idx,K,scenario,policy,R,success,T_del,D_tot,V,budget; appended "
            f"in chunks of {CHUNK_SIZE} states, so an interrupted run loses at most the chunks "
            "in flight), results_paired.csv (the same columns, then success_base, V_base, "
            "T_del_base, D_tot_base, dV, dT_del, dD_tot: the baseline's figures for that state "
            "and the differences policy - baseline), summary.csv (per scenario, K and policy: "
            "success rate; mean, median and IQM of V, T_del (delivered states) and D_tot; mean "
            "paired differences; win and tie shares; every estimate with a 95% stratified-"
            "bootstrap interval), run.json. Rerunning a command resumes it. "
            "Figures: relay-eval plot {paired,trajectories,histograms,budget,gif} ... "
            "(see relay-eval plot --help and relay-eval plot FIGURE --help)."
        ),
    )
    parser.add_argument(
        "--policy",
        nargs="+",
        default=["baseline"],
        metavar="NAME",
        help=(
            "policies to evaluate, each on the same states (default: baseline): registered "
            f"names ({policies}); an SB3 model file ending in .zip with its .meta.json beside "
            "it (relay_gym.evaluation.sb3_models.save_sb3_model); a TorchRL / BenchMARL actor "
            "file ending in .pt with its .meta.json, or a relay-train run folder (its final "
            "model); or a Python entry point "
            "module:callable returning a BatchPolicy for a RelayConfig. The label in the "
            "results is the name as given"
        ),
    )
    parser.add_argument(
        "--stochastic",
        action="store_true",
        help=(
            "sample the actions of SB3 models from their distribution (seeded by --policy-seed) "
            "instead of taking the most likely action (the default)"
        ),
    )
    parser.add_argument(
        "--fallback",
        choices=list(FALLBACK_POLICIES),
        help=(
            "also report each policy with this policy (the baseline, or the planner) taking "
            "over, in the states where the policy alone fails, from the last step at which it "
            "can still deliver within T_max; written under the label <policy>+fallback beside "
            "the policy's own rows"
        ),
    )
    parser.add_argument(
        "--no-baseline",
        action="store_true",
        help=(
            "do not add the baseline when it is not among --policy (by default it is played "
            "on the same states, for the paired columns and differences; without it they are "
            "empty)"
        ),
    )
    parser.add_argument(
        "--scenario",
        nargs="+",
        default=["all"],
        choices=[*SCENARIOS, "all"],
        metavar="NAME",
        help="scenarios: iso, iso-jam, dir, dir-jam, or all (default: all)",
    )
    parser.add_argument(
        "--agents",
        nargs="+",
        type=int,
        metavar="K",
        help="numbers of drones K to evaluate (default: 3); not with --states",
    )
    parser.add_argument(
        "--n-states",
        type=int,
        metavar="N",
        help=(
            f"states per K: the first N of the fixed evaluation sequence (default: "
            f"{DEFAULT_N_STATES}; {EVAL_SET_SIZE} is the paper's full set); not with --states"
        ),
    )
    parser.add_argument(
        "--states",
        metavar="FILE",
        help=(
            "evaluate the states of a CSV file instead (relay-gym or reference format, detected "
            "from the header; K taken from the file)"
        ),
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        help=(
            "run folder (default: eval/out/<states>_h<horizon factor>_<budget>, e.g. "
            f"eval/out/seed{EVAL_BASE_SEED}_h1.5_table)"
        ),
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=EVAL_BASE_SEED,
        help=(
            f"seed of the evaluation state sequence (default: {EVAL_BASE_SEED}, the fixed sets); "
            "not with --states"
        ),
    )
    add_game_options(parser)
    parser.add_argument(
        "--workers",
        type=int,
        default=0,
        help=(
            "worker processes (default: 0 = auto, one for small runs, two for runs of "
            f"{4 * CHUNK_SIZE} states or more)"
        ),
    )
    parser.add_argument(
        "--bootstrap",
        type=int,
        default=N_RESAMPLES,
        metavar="B",
        help=f"bootstrap resamples of the summary's intervals (default: {N_RESAMPLES})",
    )
    parser.add_argument(
        "--bootstrap-seed",
        type=int,
        default=BOOTSTRAP_SEED,
        help=f"seed of the bootstrap (default: {BOOTSTRAP_SEED})",
    )
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (by default: states done and an estimate of the time left)",
    )
    parser.add_argument(
        "--markdown", action="store_true", help="print the summary as a Markdown table as well"
    )
    return parser


def _states_tag(args: argparse.Namespace) -> str:
    return Path(args.states).stem if args.states else f"seed{args.seed}"


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _game_params(extra: dict[str, float]) -> dict:
    """The RelayConfig fields shared by every job of the run (defaults, or fixed by a file)."""
    params = {k: v for k, v in asdict(RelayConfig(**extra)).items() if k not in _PER_JOB_FIELDS}
    return params


def _check_args(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    if args.states and (args.agents is not None or args.n_states is not None):
        parser.error("--states takes K and the states from the file: do not give --agents or "
                     "--n-states with it")  # fmt: skip
    if args.states and args.seed != EVAL_BASE_SEED:
        parser.error("--seed chooses sampled states: do not give it with --states")
    if args.agents is not None and any(k < 1 for k in args.agents):
        parser.error(f"--agents: got {args.agents}; every K must be an integer >= 1")
    if args.n_states is not None and args.n_states < 1:
        parser.error(f"--n-states: got {args.n_states}; must be >= 1")
    if args.seed < 0:
        parser.error(f"--seed: got {args.seed}; must be >= 0")
    if not args.horizon_factor > 0:
        parser.error(f"--horizon-factor: got {args.horizon_factor}; must be > 0")
    if args.workers < 0:
        parser.error(f"--workers: got {args.workers}; must be >= 0 (0 = auto)")
    if args.bootstrap < 1:
        parser.error(f"--bootstrap: got {args.bootstrap}; must be >= 1")


def _unique(items: list) -> list:
    return list(dict.fromkeys(items))


def policy_spec(name: str) -> tuple[dict, str]:
    """What a ``--policy`` name stands for (recorded in ``run.json``: a label may not change its
    meaning within a run folder) and the name its policy is made from in the workers.

    A model file: its absolute path and the sha256 of the ``.zip`` and of its metadata file (a
    retrained or edited model is another policy); an entry point: its ``module:callable``; a
    registered policy: its name. ``ValueError`` for a label a CSV field cannot hold, and for a
    name that is none of these.
    """
    if any(c in name for c in ',"\n\r'):
        raise ValueError(f"--policy: got {name!r}; a policy name must not contain commas, quotes "
                         "or line breaks (it is the label in the results)")  # fmt: skip
    kind = policy_kind(name)
    if kind == "sb3 model":
        zip_path = model_path(name).resolve()
        if not zip_path.exists():
            raise ValueError(f"--policy: model file {name!r} does not exist")
        meta = meta_path(zip_path)
        spec = {
            "kind": "sb3 model",
            "path": str(zip_path),
            "sha256": _file_digest(zip_path),
            "meta_sha256": _file_digest(meta) if meta.exists() else None,
        }
        return spec, str(zip_path)
    if kind == "torch model":
        from relay_gym.evaluation.torch_models import meta_path as torch_meta
        from relay_gym.evaluation.torch_models import resolve_model_file

        pt_path = resolve_model_file(name).resolve()
        meta = torch_meta(pt_path)
        spec = {"kind": "torch model", "path": str(pt_path), "sha256": _file_digest(pt_path),
                "meta_sha256": _file_digest(meta) if meta.exists() else None}  # fmt: skip
        return spec, str(pt_path)
    if kind == "entry point":
        if not is_entry_point(name):
            raise ValueError(f"--policy: got {name!r}; an entry point has the form "
                             "module:callable, e.g. my_pkg.policies:make_policy")  # fmt: skip
        return {"kind": "entry point", "spec": name}, name
    if name not in policy_names():
        raise ValueError(
            f"--policy: got {name!r}; allowed: {', '.join(policy_names())}, an SB3 model file "
            "ending in .zip, a torch actor ending in .pt, a relay-train run folder, or an entry "
            "point module:callable"
        )
    return {"kind": "registered", "name": name}, name


def plan(args: argparse.Namespace) -> tuple[list[Job], dict, dict]:
    """The jobs of a run, its identity and this request, from parsed arguments."""
    scenarios = list(SCENARIOS) if "all" in args.scenario else _unique(args.scenario)
    policies = _unique(args.policy)
    if BASELINE not in policies and not args.no_baseline:
        policies.insert(0, BASELINE)  # every policy is paired with the baseline
    specs = {name: policy_spec(name) for name in policies}
    if args.states:
        path = Path(args.states)
        state_file = load_states(path)
        agents = [state_file.n_agents]
        sets = {state_file.n_agents: (state_file.idx, state_file.states)}
        extra = state_file.params
        source = {
            "source": "file",
            "path": str(path.resolve()),
            "sha256": _file_digest(path),
            "format": state_file.format,
        }
        n_states = len(state_file.idx)
    else:
        agents = _unique(args.agents if args.agents is not None else [3])
        n_states = args.n_states if args.n_states is not None else DEFAULT_N_STATES
        extra = {}
        sets = {K: evaluation_states(RelayConfig(n_agents=K), n_states, args.seed) for K in agents}
        source = {"source": "evaluation sequence", "seed": args.seed}
    jobs = []
    for K in agents:
        idx, states = sets[K]
        for scenario in scenarios:
            config = resolve_budget(  # a derived budget: made here, once, before any worker
                RelayConfig.for_scenario(
                    scenario,
                    n_agents=K,
                    horizon_factor=args.horizon_factor,
                    budget=args.budget,
                    **extra,
                )
            )
            if args.states:  # the file's states against SPEC.md in this scenario (jammer in C)
                check_state_file(state_file, config, f"state file {str(path)!r}")
            jobs += [
                Job(
                    config,
                    policy,
                    idx,
                    states,
                    deterministic=not args.stochastic,
                    fallback=args.fallback if args.fallback and policy != BASELINE else "",
                    source=specs[policy][1],
                )  # fmt: skip
                for policy in policies
            ]
    identity = {
        "states": source,
        "horizon_factor": args.horizon_factor,
        "budget": args.budget,
        "policy_seed": args.policy_seed,
        "chunk_size": CHUNK_SIZE,
        "game": _game_params(extra),
        "deterministic": not args.stochastic,
        "fallback": args.fallback or "none",
    }
    request = {
        "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "argv": list(args.argv),
        "scenarios": scenarios,
        "agents": agents,
        "policies": policies,
        "n_states": n_states,
        "policy_specs": {name: spec for name, (spec, _) in specs.items()},
    }
    return jobs, identity, request


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``relay-eval`` console script; returns the exit status.

    ``relay-eval plot FIGURE ...`` makes a figure (:func:`relay_gym.evaluation.plot_cli.plot_main`);
    anything else is an evaluation run."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "plot":
        from relay_gym.evaluation.plot_cli import plot_main

        return plot_main(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = argv
    _check_args(parser, args)
    try:
        jobs, identity, request = plan(args)
        out = Path(args.out) if args.out else DEFAULT_OUT_ROOT / (
            f"{_states_tag(args)}_h{args.horizon_factor:g}_{args.budget}"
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
    try:
        return _run(args, parser, jobs, out, results)
    finally:
        results.close()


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
    exit status 128 + the signal), sort results.csv, write the paired results and the summary."""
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
        written = run_chunks(chunks, results, workers=args.workers, progress=not args.no_progress)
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
    _write_paired(out / PAIRED_NAME, table)
    groups = [(j.scenario, j.config.n_agents, label, j.idx) for j in jobs for label in j.labels()]
    rows = summarize_paired(
        table, groups, baseline=BASELINE, n_resamples=args.bootstrap, seed=args.bootstrap_seed
    )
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


def _write_paired(path: Path, table: dict) -> None:
    """Every results line of the folder with the baseline's figures for the same state and the
    differences (:func:`relay_gym.evaluation.stats.pair_with_baseline`); replaces ``path``."""
    tmp = path.with_name(path.name + ".tmp")
    write_paired_csv(tmp, pair_with_baseline(table, BASELINE))
    tmp.replace(path)


if __name__ == "__main__":
    sys.exit(main())
