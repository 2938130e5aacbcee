"""Command-line options that `relay-eval` and `relay-eval plot` share."""

from __future__ import annotations

import argparse


def add_game_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--horizon-factor``, ``--budget`` and ``--policy-seed`` (same meaning everywhere)."""
    parser.add_argument(
        "--horizon-factor",
        type=float,
        default=1.5,
        help="C_time of T_max (default: 1.5, the evaluation horizon; 1.0 is the training one)",
    )
    parser.add_argument(
        "--budget",
        choices=["table", "derived"],
        default="table",
        help="budget source: the paper's table (default; K <= 20) or derived from the baseline",
    )
    parser.add_argument(
        "--policy-seed",
        type=int,
        default=0,
        help="seed of stochastic policies such as random (default: 0)",
    )
