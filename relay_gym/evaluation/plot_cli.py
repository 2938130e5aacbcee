"""``relay-eval plot FIGURE ...``: the command line of the figures in
:mod:`relay_gym.evaluation.figures` (sub-commands paired, trajectories, histograms, budget, gif,
learning-curve, scaling).

Games are built with :meth:`RelayConfig.for_scenario` and the fixed evaluation states of
:mod:`relay_gym.evaluation.states`; policies are resolved by the harness's own resolver
(:func:`relay_gym.evaluation.entry_points.resolve_policy`), as in ``relay-eval``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from relay_gym.baseline.derived_budget import resolve_budget
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.initial_states import InitialStates
from relay_gym.core.policy import BatchPolicy
from relay_gym.evaluation.entry_points import policy_label, resolve_policy, results_label
from relay_gym.evaluation.figures import (
    animate_episode,
    plot_budget,
    plot_paired,
    plot_trajectories,
    plot_value_histograms,
)
from relay_gym.evaluation.options import CommandParser, add_game_options


def build_plot_parser() -> argparse.ArgumentParser:
    """The parser of ``relay-eval plot`` (sub-commands paired, trajectories, histograms, budget,
    gif, learning-curve, scaling)."""
    from relay_gym.evaluation.states import EVAL_BASE_SEED

    parser = CommandParser(
        prog="relay-eval plot",
        description="Figures of the relay game (PNG and PDF; the animation as GIF).",
    )
    sub = parser.add_subparsers(dest="figure", required=True, metavar="FIGURE")

    def game_args(p: argparse.ArgumentParser, agents_default: list[int], one_k: bool) -> None:
        p.add_argument(
            "--scenario",
            choices=list(SCENARIOS),
            help="scenario (default: the models' own, from their metadata; else iso)",
        )
        p.add_argument(
            "--agents",
            nargs=1 if one_k else "+",
            type=int,
            metavar="K",
            help=(
                "number of drones K of the game (default: a fixed-K model's own; else 3)"
                if one_k
                else "numbers of drones K (default: a fixed-K model's own; else "
                f"{' '.join(map(str, agents_default))})"
            ),
        )
        p.set_defaults(agents_default=agents_default)
        add_game_options(p)
        p.add_argument(
            "--seed",
            type=int,
            default=EVAL_BASE_SEED,
            help=f"seed of the evaluation states (default: {EVAL_BASE_SEED})",
        )
        p.add_argument(
            "--stochastic",
            action="store_true",
            help="sample the actions of SB3 models instead of taking the mode",
        )

    p = sub.add_parser("paired", help="policy versus baseline per state, one figure per metric")
    p.add_argument("--results", required=True, metavar="CSV", help="a relay-eval results.csv")
    p.add_argument("--policy", required=True, help="the policy label in the results")
    p.add_argument("--baseline", default="baseline", help="the reference label (default: baseline)")
    p.add_argument("--scenario", nargs="+", metavar="NAME", help="scenarios (default: all found)")
    p.add_argument("--agents", nargs="+", type=int, metavar="K", help="K (default: all found)")
    p.add_argument("--out", metavar="STEM",
                   help="output stem (default: paired_<policy> beside the CSV); writes "
                   "STEM_V, STEM_T_del, STEM_D_tot .png and .pdf")  # fmt: skip

    p = sub.add_parser("trajectories", help="rollouts of chosen states, policies side by side")
    p.add_argument("--policy", nargs="+", default=["baseline"], metavar="NAME",
                   help="policies (rows): names, model .zip files or module:callable")  # fmt: skip
    p.add_argument("--states", nargs="+", type=int, default=[0, 1], metavar="IDX",
                   help="indices of evaluation states (columns; default: 0 1)")  # fmt: skip
    _stem(p, "trajectories")
    game_args(p, [3], one_k=True)

    p = sub.add_parser("histograms", help="value histograms of one policy for several K")
    _one_policy(p)
    p.add_argument("--n-states", type=int, default=1000, metavar="N",
                   help="first N evaluation states per K (default: 1000)")  # fmt: skip
    _stem(p, "value_histograms")
    game_args(p, [2, 10, 20], one_k=False)

    p = sub.add_parser("budget", help="budget(R; K) against R for several K")
    p.add_argument("--agents", nargs="+", type=int, default=[1, 3, 5, 10, 20], metavar="K",
                   help="numbers of drones K (default: 1 3 5 10 20)")  # fmt: skip
    p.add_argument("--sources", nargs="+", choices=["table", "derived"],
                   default=["table", "derived"], help="budget sources (default: both)")  # fmt: skip
    p.add_argument("--linear", action="store_true", help="linear instead of log y axis")
    _stem(p, "budget")

    p = sub.add_parser("gif", help="an animated GIF of one episode")
    _one_policy(p)
    p.add_argument("--state", type=int, default=0, metavar="IDX", help="evaluation state index")
    p.add_argument("--fps", type=int, default=8, help="frames per second (default: 8)")
    p.add_argument("--out", default="episode.gif", metavar="PATH",
                   help="output GIF (default: episode.gif)")  # fmt: skip
    game_args(p, [3], one_k=True)

    p = sub.add_parser(
        "learning-curve",
        help="evaluation V over the baseline's and success against steps and minutes, from "
        "relay-train run folders' TensorBoard logs",
    )
    p.add_argument("runs", nargs="+", metavar="RUN_DIR", help="relay-train run folders")
    p.add_argument("--labels", nargs="+", default=None, help="legend labels (default: names)")
    _stem(p, "learning_curve")

    p = sub.add_parser(
        "scaling",
        help="V / baseline V and success against K from relay-eval results, with the baseline, "
        "the planner and the paper's MAPPO and MADDPG (relay_gym.evaluation.scaling)",
    )
    p.add_argument("--results", nargs="+", required=True, metavar="CSV", help="results.csv files")
    p.add_argument("--policy", nargs="+", required=True, help="policy labels in the results")
    p.add_argument("--labels", nargs="+", default=None, help="legend labels (default: the labels)")
    p.add_argument("--scenario", default="iso", choices=list(SCENARIOS))
    p.add_argument("--trained", nargs="*", type=int, default=[], metavar="K",
                   help="K the first policy was trained on (circled)")  # fmt: skip
    p.add_argument("--out", default="scaling", metavar="STEM", help="output stem (PNG and PDF)")
    return parser


_POLICY_HELP = "policy (default: baseline)"


def _stem(p: argparse.ArgumentParser, default: str) -> None:
    help_ = f"output stem: writes STEM.png and STEM.pdf (default: {default})"
    p.add_argument("--out", default=default, metavar="STEM", help=help_)


def _one_policy(p: argparse.ArgumentParser) -> None:
    p.add_argument("--policy", default="baseline", metavar="NAME", help=_POLICY_HELP)


def _fill_game(args: argparse.Namespace, names: list[str]) -> None:
    """Scenario and K not given: those of the models among ``names`` (from their metadata, when
    they agree), else iso and the command's default K."""
    from relay_gym.evaluation.planning import model_games

    games = model_games(names)
    scenarios = {scenario for scenario, _ in games.values()}
    ks = {k for _, k in games.values() if k is not None}
    if args.scenario is None:
        args.scenario = scenarios.pop() if len(scenarios) == 1 else "iso"
    if args.agents is None:
        args.agents = [ks.pop()] if len(ks) == 1 else args.agents_default


def _game(args: argparse.Namespace, K: int) -> RelayConfig:
    return resolve_budget(
        RelayConfig.for_scenario(
            args.scenario, n_agents=K, horizon_factor=args.horizon_factor, budget=args.budget
        )
    )


def _states(args: argparse.Namespace, config: RelayConfig, idx: Sequence[int]) -> InitialStates:
    from relay_gym.evaluation.states import evaluation_states

    if min(idx) < 0:
        raise ValueError(f"states: got {list(idx)}; indices must be >= 0")
    _, states = evaluation_states(config, max(idx) + 1, args.seed)
    return states.subset(np.asarray(idx))


def _policy(args: argparse.Namespace, name: str, config: RelayConfig) -> BatchPolicy:
    return resolve_policy(name, config, args.policy_seed, deterministic=not args.stochastic)


def plot_main(argv: Sequence[str] | None = None) -> int:
    """``relay-eval plot FIGURE ...``: make one figure; returns the exit status."""
    parser = build_plot_parser()
    args = parser.parse_args(argv)
    try:
        paths = _run_plot(args)
    except ValueError as exc:
        parser.exit(2, f"relay-eval plot: error: {exc}\n")
    for path in paths:
        print(f"relay-eval plot: wrote {path}")
    return 0


def _run_plot(args: argparse.Namespace) -> list[Path]:
    if args.figure == "paired":
        from relay_gym.evaluation.results import read_results

        csv = Path(args.results)
        if not csv.exists():
            raise ValueError(f"--results: {str(csv)!r} does not exist")
        out = args.out or csv.parent / f"paired_{Path(args.policy).name.replace(':', '_')}"
        return plot_paired(
            read_results(csv),
            out,
            results_label(args.policy),
            results_label(args.baseline),
            scenarios=args.scenario,
            agents=args.agents,
        )
    if args.figure == "budget":
        return plot_budget(args.agents, args.out, args.sources, log_y=not args.linear)
    if args.figure == "scaling":
        from relay_gym.evaluation.scaling import plot_scaling, read_many

        policies = [results_label(name) for name in args.policy]
        trained = {policies[0]: args.trained} if args.trained else None
        return plot_scaling(read_many(args.results), args.out, policies, args.scenario,
                            args.labels, trained)  # fmt: skip
    if args.figure == "learning-curve":
        from relay_gym.evaluation.learning_curves import plot_learning_curves

        return plot_learning_curves(args.runs, args.out, args.labels)
    if args.figure in ("trajectories", "histograms", "gif"):
        _fill_game(args, args.policy if isinstance(args.policy, list) else [args.policy])
    if args.figure == "trajectories":
        config = _game(args, args.agents[0])
        states = _states(args, config, args.states)
        policies = {policy_label(name): _policy(args, name, config) for name in args.policy}
        labels = [f"state {i}" for i in args.states]
        return plot_trajectories(config, states, policies, args.out, labels)
    if args.figure == "histograms":
        from relay_gym.core.rollout import rollout

        if args.n_states < 1:
            raise ValueError(f"--n-states: got {args.n_states}; must be >= 1")
        values = {}
        for K in args.agents:
            config = _game(args, K)
            states = _states(args, config, list(range(args.n_states)))
            values[K] = rollout(_policy(args, args.policy, config), config, states)["V"]
        title = f"{policy_label(args.policy)}, {args.scenario}"
        return plot_value_histograms(values, args.out, title)
    config = _game(args, args.agents[0])
    states = _states(args, config, [args.state])
    policy = _policy(args, args.policy, config)
    title = f"{policy_label(args.policy)}, {args.scenario}, K={config.n_agents}, state {args.state}"
    return [animate_episode(config, states, policy, args.out, fps=args.fps, title=title)]
