"""From ``relay-eval``'s parsed arguments to the run's jobs: what each ``--policy`` name stands for
(:func:`policy_spec`), the state sets, and the run folder's identity (:func:`plan`).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict
from pathlib import Path

from relay_gym.baseline.derived_budget import resolve_budget
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.evaluation.arguments import DEFAULT_N_STATES
from relay_gym.evaluation.entry_points import is_entry_point, policy_kind, results_label
from relay_gym.evaluation.policies import policy_names
from relay_gym.evaluation.runner import CHUNK_SIZE, Job
from relay_gym.evaluation.states import check_state_file, evaluation_states, load_states
from relay_gym.models.envelope import recipe
from relay_gym.models.formats import MODEL_KINDS, file_sha256, find_model, model_metadata

#: Game parameters fixed for the whole run folder (the rest of RelayConfig is per job).
_PER_JOB_FIELDS = ("n_agents", "directional", "jammer", "horizon_factor", "budget")
#: The policy every other one is paired with.
BASELINE = "baseline"


def states_tag(args: argparse.Namespace) -> str:
    """The name of the state source in the default run folder (the file's stem, or seed<S>)."""
    return Path(args.states).stem if args.states else f"seed{args.seed}"


def _game_params(extra: dict[str, float]) -> dict:
    """The RelayConfig fields shared by every job of the run (defaults, or fixed by a file)."""
    params = {k: v for k, v in asdict(RelayConfig(**extra)).items() if k not in _PER_JOB_FIELDS}
    return params


def _unique(items: list) -> list:
    return list(dict.fromkeys(items))


def policy_spec(name: str, run_model: str | None = None) -> tuple[dict, str]:
    """What a ``--policy`` name stands for (recorded in ``run.json``: a label may not change its
    meaning within a run folder) and the name its policy is made from in the workers; a
    relay-train run folder is played by its ``run_model`` when given (``final_model`` or
    ``best_model``: ``ValueError`` when the folder has none).

    A model file: its absolute path and the sha256 of the ``.zip`` and of its metadata file (a
    retrained or edited model is another policy); an entry point: its ``module:callable``; a
    registered policy: its name. ``ValueError`` for a label a CSV field cannot hold, and for a
    name that is none of these.
    """
    if any(c in name for c in ',"\n\r'):
        raise ValueError(f"--policy: got {name!r}; a policy name must not contain commas, quotes "
                         "or line breaks (it is the label in the results)")  # fmt: skip
    kind = policy_kind(name)
    if kind in MODEL_KINDS:
        found = find_model(name, run_model=run_model)  # not its final model: it says so
        if found is None:
            raise ValueError(f"--run-model: run folder {name!r} has no {run_model}")
        path = found.format.model_file(found.path).resolve()
        if not path.exists():
            raise ValueError(f"--policy: model file {name!r} does not exist")
        meta = found.format.meta_path(path) if found.which != "rl-zoo3" else None
        spec = {"kind": kind, "path": str(path), "sha256": file_sha256(path),
                "meta_sha256": file_sha256(meta) if meta and meta.exists() else None}  # fmt: skip
        return spec, str(path)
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


def run_model_stem(args: argparse.Namespace) -> str | None:
    """relay-eval ``--run-model`` (``final`` or ``best``) as the run folder's model name
    (``final_model``, ``best_model``); None when not given."""
    choice = getattr(args, "run_model", None)
    return f"{choice}_model" if choice else None


def model_games(
    policies: list[str], run_model: str | None = None
) -> dict[str, tuple[str, int | None]]:
    """(scenario, K: None when team-size invariant) of each model among ``policies``, from its
    metadata (a run folder's ``run_model`` when given)."""
    games = {}
    for name in policies:
        if policy_kind(name) in MODEL_KINDS:
            meta = model_metadata(name, run_model)
            k = None if meta.get("team_size_invariant") else int(meta["n_agents"])
            games[name] = (meta["scenario"], k)
    return games


def _games(args: argparse.Namespace, policies: list[str]) -> tuple[list[str], list[int] | None]:
    """The scenarios and K (None: the default or the state file's) of the run: as given, else
    the models' own (:func:`model_games`: when every model names the same), else all four
    scenarios and K = 3. ``ValueError`` in one line for a given scenario or K that a model was
    not trained on, and for models of different games without --scenario / --agents."""
    games = model_games(policies, run_model_stem(args))
    scenarios = None
    if args.scenario is not None:
        scenarios = list(SCENARIOS) if "all" in args.scenario else _unique(args.scenario)
    agents = _unique(args.agents) if args.agents is not None else None
    for name, (scenario, k) in games.items():
        if scenarios is not None and scenarios != [scenario]:
            raise ValueError(f"--scenario: model {name!r} was trained on {scenario!r}, "
                             f"requested {' '.join(args.scenario)}; give --scenario {scenario} "
                             "or leave it out")  # fmt: skip
        if k is not None and agents is not None and agents != [k]:
            raise ValueError(f"--agents: model {name!r} was trained for K={k}, requested "
                             f"K={' '.join(map(str, agents))}; give --agents {k} or leave it "
                             "out")  # fmt: skip
    found = _unique([scenario for scenario, _ in games.values()])
    found_k = _unique([k for _, k in games.values() if k is not None])
    for option, values in (("--scenario", found), ("--agents", found_k)):
        if len(values) > 1:
            raise ValueError(f"{option}: the models play {', '.join(map(str, values))}; "
                             "evaluate them in separate runs")  # fmt: skip
    return scenarios or found or list(SCENARIOS), agents or found_k or None


def label_recipes(specs: dict[str, dict]) -> dict[str, str]:
    """How each model among the labels of ``specs`` (label -> what it stands for, as run.json
    records it) was trained, from its metadata (:func:`relay_gym.models.envelope.recipe`: from
    scratch, warm start from EXPERT, or unknown, also for a model file no longer there); other
    policies have none ("")."""
    out = {}
    for label, spec in specs.items():
        out[label] = ""
        if spec.get("kind") in MODEL_KINDS:
            try:
                out[label] = recipe(model_metadata(spec["path"]))
            except (ValueError, OSError, KeyError):
                out[label] = recipe({})
    return out


def plan(args: argparse.Namespace) -> tuple[list[Job], dict, dict]:
    """The jobs of a run, its identity and this request, from parsed arguments."""
    policies = _unique([results_label(name) for name in args.policy or ["baseline"]])
    if BASELINE not in policies and not args.no_baseline:
        policies.insert(0, BASELINE)  # every policy is paired with the baseline
    specs = {name: policy_spec(name, run_model_stem(args)) for name in policies}
    scenarios, given_agents = _games(args, policies)
    if args.states:
        path = Path(args.states)
        state_file = load_states(path)
        agents = [state_file.n_agents]
        sets = {state_file.n_agents: (state_file.idx, state_file.states)}
        extra = state_file.params
        source = {
            "source": "file",
            "path": str(path.resolve()),
            "sha256": file_sha256(path),
            "format": state_file.format,
        }
        n_states = len(state_file.idx)
    else:
        agents = given_agents or [3]
        n_states = args.n_states if args.n_states is not None else DEFAULT_N_STATES
        extra = {}
        sets = {  # the states depend on K alone; the budget only has to allow that K
            K: evaluation_states(RelayConfig(n_agents=K, budget=args.budget), n_states, args.seed)
            for K in agents
        }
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
