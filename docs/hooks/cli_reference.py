"""MkDocs hook: the CLI reference from the real argparse parsers, so it cannot drift.

A page line ``<!-- cli: NAME -->`` is replaced by the ``--help`` text of that command (and of
each of its sub-commands) as the installed package prints it. NAME is one of :data:`PARSERS`;
a command whose module is not importable is an error, not a silent gap (except the
commands of :data:`OPTIONAL`).
"""

from __future__ import annotations

import argparse
import importlib
import os
import re

#: command -> (module, function returning its ArgumentParser)
PARSERS = {
    "relay-eval": ("relay_gym.evaluation.arguments", "build_parser"),
    "relay-eval plot": ("relay_gym.evaluation.plot_cli", "build_plot_parser"),
    "relay-eval export": ("relay_gym.evaluation.interop_cli", "build_parser"),
    "relay-train": ("relay_gym.training.cli", "build_parser"),
    "relay-sweep": ("relay_gym.sweep.cli", "build_parser"),
}
_MARK = re.compile(r"^<!-- cli: (?P<name>[\w\- ]+?) -->$", re.MULTILINE)


def parser_of(name: str) -> argparse.ArgumentParser:
    """The parser of command ``name`` (see :data:`PARSERS`)."""
    module, func = PARSERS[name]
    return getattr(importlib.import_module(module), func)()


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:  # argparse keeps sub-commands in a private action
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


#: commands that a checkout may not have yet (their page says so instead of failing the build)
OPTIONAL = {"relay-sweep"}


def help_markdown(name: str) -> str:
    os.environ["COLUMNS"] = "100"  # argparse wraps to the terminal width: fix it
    try:
        parser = parser_of(name)
    except ModuleNotFoundError as exc:
        if name not in OPTIONAL or exc.name != PARSERS[name][0]:
            raise
        return f"(`{name}` is not part of this checkout.)"
    parser.prog = name
    parts = [f"```text\n{parser.format_help().rstrip()}\n```"]
    for sub, p in _subparsers(parser).items():
        p.prog = f"{name} {sub}"
        parts.append(f"#### `{name} {sub}`\n\n```text\n{p.format_help().rstrip()}\n```")
    return "\n\n".join(parts)


def on_page_markdown(markdown: str, **kwargs: object) -> str:
    return _MARK.sub(lambda m: help_markdown(m.group("name")), markdown)
