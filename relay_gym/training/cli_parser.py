"""relay-train's command line: the parser, ``--agents``' K and the parsed command as
:class:`~relay_gym.training.loader.TrainArgs` (:func:`train_args`).

An option that takes one value may be given once: a repeat is refused in one line (argparse
would keep the last use without a word). ``--agents`` and ``--set`` add to their earlier uses.
The help texts that name defaults read them from the defaults table and the algorithm records,
so they say what a run gets.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from relay_gym.core.config import ACTION_TYPES
from relay_gym.core.scenarios import SCENARIO_NAMES
from relay_gym.training.algorithms import algorithm_record, algorithm_records
from relay_gym.training.frameworks import algorithm_names, table_defaults
from relay_gym.training.loader import TrainArgs
from relay_gym.training.setting_values import EXPERTS
from relay_gym.training.settings import DEFAULTS_CHOICES, RunSettings


class _Once(argparse.Action):
    """Store the option's value; refuse a second use of the option (one line, exit 2)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:  # fmt: skip
        seen = getattr(namespace, "_once_given", None)
        if seen is None:
            seen = set()
            namespace._once_given = seen
        if self.dest in seen:
            parser.error(f"{option_string} given twice (last: {values!r}); give it once")
        seen.add(self.dest)
        setattr(namespace, self.dest, values)


def _default_action_types() -> str:
    """The action type each algorithm gets from its defaults (iso, K = 3), from scratch and
    with ``--warm-start`` where that changes it."""
    plain: dict[str, list[str]] = {}
    warm: dict[str, list[str]] = {}
    fallback = RunSettings.__dataclass_fields__["action_type"].default
    for record in algorithm_records():
        for by_type, with_warm in ((plain, False), (warm, True)):
            if with_warm and not record.warm_start:
                continue
            merged: dict[str, Any] = {}
            for layer in table_defaults(record.name, "iso", 3, warm_start=with_warm):
                merged.update(layer.data)
            by_type.setdefault(merged.get("action_type", fallback), []).append(record.name)
    text = "; ".join(f"{t} for {', '.join(names)}" for t, names in sorted(plain.items()))
    return text + " (with --warm-start: " + "; ".join(
        f"{t} for {', '.join(names)}" for t, names in sorted(warm.items())) + ")"  # fmt: skip


def _warm_start_help() -> str:
    takers = ", ".join(r.name for r in algorithm_records() if r.warm_start)
    return (
        "warm start: before learning, the new model imitates an expert (planner: "
        "relay_gym.planner; baseline: relay_gym.baseline) on its training episodes, then "
        "learns with the fine-tune settings of the defaults table's warm_start section for the "
        "algorithm, scenario and K (e.g. MAPPO: continuous actions, a smaller learning rate and "
        "clip range, no entropy bonus, no aids), which come with this option only; config.yaml "
        f"records the recipe. Default: none, the learner alone from scratch. For: {takers}"
    )


def build_parser() -> argparse.ArgumentParser:
    """relay-train's argument parser."""
    p = argparse.ArgumentParser(
        prog="relay-train",
        description="Train a policy for the relay game into a run folder: config.yaml, "
        "TensorBoard logs (tb/), checkpoints/, best and final models, status.json. From its "
        "defaults a run trains the learner alone, from scratch (no imitation of the planner or "
        "the baseline unless --warm-start asks for it). Steps are game steps (one step of one "
        "game, all K drones), whatever the view. Options that take one value may be given "
        "once; --agents and --set add to their earlier uses. Exit status: 0 finished, 1 "
        "failed while training, 2 refused (nothing written), 130 interrupted.",
    )
    once = {"action": _Once, "default": None}
    p.add_argument("--algo", required=True, choices=algorithm_names(), help="algorithm",
                   action=_Once)  # fmt: skip
    p.add_argument("--view", choices=["slot", "game"], **once,
                   help="slot: one policy shared by the drones; game: one centralized policy on "
                   "the global state (default: the defaults table's, else slot)")  # fmt: skip
    p.add_argument("--critic", choices=["local", "global"], **once,
                   help="global: the value network sees the global state, the actor only the "
                   "drone's observation (PPO/A2C, slot view; default: local)")  # fmt: skip
    p.add_argument("--scenario", choices=list(SCENARIO_NAMES), **once,
                   help="default: iso (--resume: the run's)")  # fmt: skip
    p.add_argument("--agents", nargs="+", action="extend", default=None, metavar="K",
                   help="drones K (default: 3; --resume: the run's); several K, as a list or a "
                   "range A-B (e.g. 1 3 5 or 1-9), train one team-size-invariant policy on all "
                   "of them (--algo set-mappo: its stages cycle the K in this order); a repeated "
                   "--agents adds its K")  # fmt: skip
    p.add_argument("--action-type", choices=list(ACTION_TYPES), **once,
                   help="default: the defaults table's: " + _default_action_types())  # fmt: skip
    p.add_argument("--steps", type=int, metavar="N", **once,
                   help="training length in game steps, in all (default: 100000; --resume: the "
                   "run's, or a longer one)")  # fmt: skip
    p.add_argument("--seed", type=int, **once, help="seed (default: 0; --resume: the run's)")
    p.add_argument("--out", required=True, metavar="RUN_DIR", action=_Once, help="run folder")
    p.add_argument("--warm-start", choices=list(EXPERTS), metavar="{planner,baseline}", **once,
                   help=_warm_start_help())  # fmt: skip
    p.add_argument("--device", metavar="DEVICE", **once,
                   help="where the networks train: auto (default: cuda:0 when torch sees a GPU, "
                   "else cpu), cpu, cuda or cuda:N; refused when that device is absent; saved "
                   "in config.yaml, and a --resume may change it")  # fmt: skip
    p.add_argument("--hyperparams", metavar="FILE", **once,
                   help="YAML settings file (e.g. train/ppo_slot_iso_K3.yaml)")  # fmt: skip
    p.add_argument("--set", dest="overrides", action="extend", nargs="+", default=[],
                   metavar="KEY=VALUE",
                   help="override settings, dotted keys, YAML values (e.g. "
                   "hyperparams.learning_rate=1e-4 aids.bonus=null n_games=32); a repeated --set "
                   "adds its overrides, later ones win")  # fmt: skip
    p.add_argument("--defaults", choices=DEFAULTS_CHOICES, action=_Once, default="tuned",
                   help="the defaults table's entries a new run takes: tuned (default: the "
                   "algorithm's base entry, then its entries for the scenario and K, each a "
                   "learner-side setting such as the paper's aids for MAPPO at iso K = 1-5; "
                   "never a warm start) or base (the algorithm's base entry alone: the first "
                   "round's defaults, what the models of models/models.csv marked so were "
                   "trained with); with --warm-start, the same choice applies to its section; a "
                   "new run only: --resume continues with the run's saved settings")  # fmt: skip
    p.add_argument("--resume", action="store_true",
                   help="continue the run in RUN_DIR from its newest checkpoint, with its saved "
                   "settings (a changed option is refused; --steps may grow, --device may "
                   "change)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p  # fmt: skip


def parse_agents(values: list[str] | None) -> list[int] | None:
    """The K of ``--agents``: integers >= 1 and ranges ``A-B`` (A <= B, both ends included),
    in the order given; None when not given. ``ValueError`` for anything else or a K twice."""
    if values is None:
        return None
    ks: list[int] = []
    for text in values:
        low, sep, high = text.partition("-")
        try:
            ends = (int(low), int(high)) if sep else (int(text), int(text))
        except ValueError:
            raise ValueError(
                f"--agents: got {text!r}; allowed: an integer >= 1 or a range A-B"
            ) from None
        if ends[0] < 1 or ends[1] < ends[0]:
            raise ValueError(f"--agents: got {text!r}; allowed: K >= 1, a range A-B with A <= B")
        ks += range(ends[0], ends[1] + 1)
    if len(set(ks)) != len(ks):
        raise ValueError(f"--agents: K given twice in {' '.join(values)!r}")
    return ks


def train_args(ns: argparse.Namespace, argv: Sequence[str]) -> TrainArgs:
    """The parsed command line ``ns`` as :class:`TrainArgs`; ``ValueError`` (one line) for a
    bad ``--agents``, or several K for an algorithm that trains one K."""
    ks = parse_agents(ns.agents)
    if ks is not None and len(ks) > 1 and not algorithm_record(ns.algo).team_sizes:
        several = " ".join(ns.agents)
        algos = "/".join(r.name for r in algorithm_records() if r.team_sizes)
        raise ValueError(f"--agents: several K ({several}) train one policy across team sizes: "
                         f"only --algo {algos}")  # fmt: skip
    return TrainArgs(
        algo=ns.algo, scenario=ns.scenario, agents=None if ks is None else ks[0],
        stage_agents=ks if ks is not None and len(ks) > 1 else None,
        steps=ns.steps, seed=ns.seed, out=Path(ns.out), view=ns.view, critic=ns.critic,
        action_type=ns.action_type, hyperparams=ns.hyperparams, overrides=list(ns.overrides),
        warm_start=ns.warm_start, device=ns.device, defaults=ns.defaults, resume=ns.resume,
        progress_bar=not ns.no_progress, argv=list(argv),
    )  # fmt: skip
