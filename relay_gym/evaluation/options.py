"""Command-line options that `relay-eval` and `relay-eval plot` share, and their parser class:
an option is never silently cut to its last use.

:class:`CommandParser` gives every option that takes a list (``nargs="+"`` or ``"*"``) the
``extend`` rule (``--policy a --policy b`` plays a and b; the first use replaces the default) and
refuses a second use of an option that takes one value (``--seed 1 --seed 2``) with one line.
Flags (``store_true``) may be repeated: they mean the same each time.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any


def _seen(parser: argparse.ArgumentParser) -> set[str]:
    return parser.__dict__.setdefault("_options_seen", set())


class _Extend(argparse.Action):
    """Each use adds its values to the earlier uses' (the first replaces the default)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:  # fmt: skip
        items = list(getattr(namespace, self.dest) or []) if self.dest in _seen(parser) else []
        _seen(parser).add(self.dest)
        setattr(namespace, self.dest, items + list(values))


class _Once(argparse.Action):
    """A single-valued option: a second use is refused."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:  # fmt: skip
        if self.dest in _seen(parser):
            parser.error(f"{option_string}: given twice ({getattr(namespace, self.dest)!r}, then "
                         f"{values!r}); give it once")  # fmt: skip
        _seen(parser).add(self.dest)
        setattr(namespace, self.dest, values)


class CommandParser(argparse.ArgumentParser):
    """An ArgumentParser whose options are never silently cut to their last use (module
    docstring); its sub-command parsers are of the same class."""

    def add_argument(self, *args: Any, **kwargs: Any) -> argparse.Action:
        optional = bool(args) and args[0].startswith("-")
        if optional and kwargs.get("action") is None:
            kwargs["action"] = _Extend if kwargs.get("nargs") in ("+", "*") else _Once
        return super().add_argument(*args, **kwargs)

    def parse_known_args(self, args: Sequence[str] | None = None,
                         namespace: argparse.Namespace | None = None) -> Any:  # fmt: skip
        _seen(self).clear()
        return super().parse_known_args(args, namespace)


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
    parser.add_argument("--policy-seed", type=int, default=0,
                        help="seed of stochastic policies such as random (default: 0)")  # fmt: skip
