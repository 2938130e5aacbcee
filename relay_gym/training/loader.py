"""The one loader of a new run's settings: defaults table, then ``--hyperparams``, the options
and ``--set`` (the layers of :mod:`relay_gym.training.settings`), into a
:class:`~relay_gym.training.settings.RunSettings`."""

from __future__ import annotations

from typing import Any

from relay_gym.core.config import SCENARIOS
from relay_gym.training.frameworks import algorithm_names, table_defaults
from relay_gym.training.settings import (
    COMMAND_LINE_DEFAULTS,
    COMMAND_LINE_KEYS,
    DEFAULTS_CHOICES,
    RunSettings,
    TrainArgs,
    as_choice,
    as_int,
    command_layers,
    merge_layers,
)


def load_settings(args: TrainArgs) -> tuple[RunSettings, dict[str, Any]]:
    """The settings of a new run for ``args`` and where they came from (``sources``: the
    defaults-table entries used and, per dotted key, the layer that set it).

    ``ValueError`` (one line, naming the key) for an unknown algorithm, key or value. The
    algorithm's ``hyperparams`` are checked later by its framework
    (:func:`relay_gym.training.frameworks.check_settings`).
    """
    if args.algo not in algorithm_names():
        raise ValueError(f"--algo: got {args.algo!r}; allowed: {', '.join(algorithm_names())}")
    given = {k: getattr(args, k) for k in COMMAND_LINE_KEYS[1:]}
    cli = {k: (COMMAND_LINE_DEFAULTS[k] if v is None else v) for k, v in given.items()}
    # the table is keyed by scenario and K: check those before looking them up
    as_choice("--scenario", cli["scenario"], SCENARIOS)
    as_int("--agents", cli["agents"], 1)
    if args.defaults not in DEFAULTS_CHOICES:
        raise ValueError(f"--defaults: got {args.defaults!r}; allowed: "
                         f"{', '.join(DEFAULTS_CHOICES)}")  # fmt: skip
    table_layers = table_defaults(args.algo, cli["scenario"], cli["agents"],
                                  base_only=args.defaults == "base")  # fmt: skip
    layers = [*table_layers, *command_layers(args)]
    merged, origin = merge_layers(layers)
    merged.update(algo=args.algo, **cli)
    settings = RunSettings.from_dict(merged)
    sources = {"defaults": [layer.source for layer in table_layers], "set_by": origin}
    return settings, sources


def resolve_settings(args: TrainArgs) -> RunSettings:
    """:func:`load_settings` without the sources."""
    return load_settings(args)[0]
