"""``relay-eval export``: results as marl-eval's JSON and rliable's score arrays.

    relay-eval export SOURCE [SOURCE ...] --out DIR [--plots]
    python -m relay_gym.evaluation.interop_cli SOURCE [SOURCE ...] --out DIR [--plots]

What a SOURCE is and what is written: :mod:`relay_gym.evaluation.interop`. Exit status 0, or 2
with one line for a bad source (or ``--plots`` without rliable).
"""

from __future__ import annotations

import argparse
import sys

from relay_gym.evaluation.interop import export


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="relay-eval export",
        description="Write results as marl-eval's JSON and rliable's score arrays "
        "(and, with --plots, rliable's performance profile and aggregate intervals).",
    )
    p.add_argument("sources", nargs="+", metavar="SOURCE",
                   help="a relay-sweep tree, or relay-eval run folders / results.csv files "
                   "(the i-th is run i)")  # fmt: skip
    p.add_argument("--out", required=True, help="folder for marl_eval.json and scores.npz")
    p.add_argument("--plots", action="store_true",
                   help="also draw rliable's figures (needs the extra 'rliable')")  # fmt: skip
    p.add_argument("--reps", type=int, default=2000, help="bootstrap resamples of the figures")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``relay-eval export`` and ``python -m relay_gym.evaluation.interop_cli``."""
    args = build_parser().parse_args(argv)
    try:
        written = export(args.sources, args.out, plots=args.plots, reps=args.reps)
    except (ValueError, ImportError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
