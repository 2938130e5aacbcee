"""The command line of ``relay-eval`` runs: the argument parser and the checks of its arguments.

:mod:`relay_gym.evaluation.cli` parses with :func:`build_parser`, checks with :func:`check_args`,
turns the arguments into jobs with :mod:`relay_gym.evaluation.planning` and plays them with
:func:`relay_gym.evaluation.runner.run_chunks` on the chosen ``--backend``.
"""

from __future__ import annotations

import argparse

from relay_gym.core.config import SCENARIOS
from relay_gym.evaluation.options import CommandParser, add_game_options
from relay_gym.evaluation.policies import policy_descriptions
from relay_gym.evaluation.runner import BACKENDS, CHUNK_SIZE
from relay_gym.evaluation.states import EVAL_BASE_SEED, EVAL_SET_SIZE
from relay_gym.evaluation.stats import BOOTSTRAP_SEED, N_RESAMPLES
from relay_gym.models.formats import FORMATS

#: --n-states when not given: enough for a quick look in under a minute.
DEFAULT_N_STATES = 1000
#: Policies that can take over as --fallback (they deliver from any mid-game state).
FALLBACK_POLICIES = ("baseline", "planner")


def build_parser() -> argparse.ArgumentParser:
    """The ``relay-eval`` argument parser (evaluation runs; ``plot`` is dispatched before it)."""
    policies = "; ".join(f"{k}: {v}" for k, v in policy_descriptions().items())
    formats = ", ".join(f"{f.name}: *{f.suffix}" for f in FORMATS)
    parser = CommandParser(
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
            "--out: results.csv (idx,K,scenario,policy,R,success,T_del,D_tot,V,budget,recipe; "
            f"appended in chunks of {CHUNK_SIZE} states, so an interrupted run loses at most the "
            "chunks in flight), results_paired.csv (those columns up to budget, then "
            "success_base, V_base, "
            "T_del_base, D_tot_base, dV, dT_del, dD_tot: the baseline's figures for that state "
            "and the differences policy - baseline; then recipe), summary.csv (per scenario, K "
            "and policy, with its recipe: "
            "success rate; mean, median and IQM of V, T_del (delivered states) and D_tot; mean "
            "paired differences; win and tie shares; every estimate with a 95% stratified-"
            "bootstrap interval), run.json. A model's recipe is how it was trained, from its "
            "metadata: from scratch, warm start from EXPERT, or unknown (saved before models "
            "recorded it); other policies have none. Rerunning a command resumes it. "
            "Figures: relay-eval plot {paired,trajectories,histograms,budget,gif,learning-curve} "
            "... "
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
            f"names ({policies}); a model file with its .meta.json beside it ({formats}), a "
            "relay-train run folder (its final model, else its best, else its newest "
            "checkpoint) or an rl-zoo3 run folder; or a Python entry point "
            "module:callable returning a BatchPolicy for a RelayConfig. Repeated uses add up. "
            "The label in the results is the name as given (a model's path relative to the "
            "working folder when it lies under it, else absolute: one label however it is typed)"
        ),
    )
    parser.add_argument(
        "--run-model",
        choices=["final", "best"],
        help=(
            "play each relay-train run folder among --policy by this model: final_model, or "
            "best_model (the best by the run's own held-out evaluations); an error for a "
            "folder without it (default: the final model, else the best, else the newest "
            "checkpoint)"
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
        choices=[*SCENARIOS, "all"],
        metavar="NAME",
        help=(
            "scenarios: iso, iso-jam, dir, dir-jam, or all (default: the scenario of the "
            "--policy models, from their metadata; without models, all)"
        ),
    )
    parser.add_argument(
        "--agents",
        nargs="+",
        type=int,
        metavar="K",
        help=(
            "numbers of drones K to evaluate (default: the K of the --policy models trained "
            "for one K, from their metadata; else 3); not with --states"
        ),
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
        "--backend",
        choices=list(BACKENDS),
        default="local",
        help=(
            "where the chunks are played: local (this process or a process pool of --workers; "
            "the default) or ray (each chunk a Ray task; needs the relay-gym[ray] extra). Both "
            "write the same rows"
        ),
    )
    parser.add_argument(
        "--address",
        metavar="ADDR",
        help=(
            "with --backend ray: the Ray cluster to use (host:port of its head, or 'auto'); "
            "default: a local Ray instance with --workers CPUs (0: all), stopped at the end"
        ),
    )
    parser.add_argument(
        "--bootstrap",
        type=int,
        default=N_RESAMPLES,
        metavar="B",
        help=f"bootstrap resamples of the summary's intervals (default: {N_RESAMPLES})",
    )
    parser.add_argument("--bootstrap-seed", type=int, default=BOOTSTRAP_SEED,
                        help=f"seed of the bootstrap (default: {BOOTSTRAP_SEED})")  # fmt: skip
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (by default: states done and an estimate of the time left)",
    )
    parser.add_argument("--markdown", action="store_true",
                        help="print the summary as a Markdown table as well")  # fmt: skip
    return parser


def check_args(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Exit through ``parser.error`` on arguments that contradict each other or are out of range."""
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
    if args.address is not None and args.backend != "ray":
        parser.error("--address names a Ray cluster: give it with --backend ray")
    if args.backend == "ray":
        from relay_gym.evaluation.ray_backend import INSTALL_HINT, ray_installed

        if not ray_installed():
            parser.error(f"--backend ray: {INSTALL_HINT}")
