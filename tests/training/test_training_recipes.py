"""Every shipped relay-train command still trains what it trained (issue 30, item 7).

The commands of ``models/models.csv``, ``train/queue_*.txt`` and the shipped grids are resolved
with relay-train's own parser and loader (:func:`relay_gym.training.cli.resolve_command`;
nothing is trained) and compared with ``fixtures/recipes_before_issue30.json``: the settings the
same models were trained with, resolved by the code before the warm start became
``--warm-start`` (commit 7cc770b, its commands; ``device`` is new and left out). Two grids'
PPO and A2C cells are left out on purpose: they asked for "from scratch" with
``--set warm_start=null`` and got the warm start's fine-tune settings by accident (issue 30);
they now train PPO and A2C from the learner's own defaults.

Whether a model was warm-started is read from its name, independently of the code: ``*_pl_*``
and the set models imitated the planner, ``*_bc_*`` the baseline, all others none.
"""

from __future__ import annotations

import csv
import json
import shlex
from pathlib import Path

import pytest

from relay_gym.sweep.cells import expand, train_command
from relay_gym.sweep.grid import load_grid
from relay_gym.training.cli import resolve_command

ROOT = Path(__file__).resolve().parents[2]
BEFORE = json.loads(
    (Path(__file__).parents[1] / "fixtures" / "recipes_before_issue30.json").read_text()
)
MODELS = list(csv.DictReader((ROOT / "models" / "models.csv").open()))


def _resolved(argv: list[str]) -> dict:
    settings = resolve_command(argv).to_dict()
    assert settings.pop("device") in ("cpu", "cuda:0")
    return settings


def _queue_lines() -> list[tuple[str, str]]:
    out = []
    for queue in sorted((ROOT / "train").glob("queue_*.txt")):
        for i, line in enumerate(queue.read_text().splitlines(), 1):
            if line.startswith("relay-train"):
                out.append((f"{queue.name}:{i}", line))
    return out


def _expert_by_name(file: str) -> str | None:
    if "_pl_" in file or file.startswith("set_"):
        return "planner"
    if "_bc_" in file:
        return "baseline"
    return None


@pytest.mark.parametrize("row", MODELS, ids=[r["file"] for r in MODELS])
def test_each_models_csv_command_trains_what_its_model_was_trained_with(row) -> None:
    argv = shlex.split(row["command"], comments=True)  # a best model's "# best_model at N"
    assert argv[0] == "relay-train"
    settings = _resolved(argv[1:])
    assert settings == BEFORE[f"models.csv:{row['file']}"]
    expert = _expert_by_name(row["file"])
    got = settings["warm_start"]["expert"] if settings["warm_start"] else None
    assert got == expert
    # the warm start is said on the command line exactly where the model was warm-started
    assert ("--warm-start" in argv) == (expert is not None)
    if expert is not None:
        assert argv[argv.index("--warm-start") + 1] == expert


@pytest.mark.parametrize("where,line", _queue_lines(), ids=[w for w, _ in _queue_lines()])
def test_each_queue_line_trains_what_it_trained(where, line) -> None:
    argv = shlex.split(line)[1:]
    settings = _resolved(argv)
    assert settings == BEFORE[where]
    assert ("--warm-start" in argv) == (settings["warm_start"] is not None)


#: Grid cells trained from the defaults that a later tuned entry changed on purpose, with what
#: that entry sets (merged over the old settings, the rest unchanged): defaults.yaml sac.iso.3-5,
#: SAC's K = 1 entry carried to K = 3 and 5 (issue 32's from-scratch SAC).
RETUNED = {
    "paper_full.yaml:sac/iso/3": {
        "hyperparams": {
            "gradient_steps": 8,
            "ent_coef": 0.005,
            "policy_kwargs": {"net_arch": [64, 64]},
        },
        "eval": {"every": 25000},
        "checkpoint_every": 25000,
    },
}


def _merged(before: dict, change: dict) -> dict:
    out = dict(before)
    for key, value in change.items():
        out[key] = (
            _merged(before[key], value)
            if isinstance(value, dict) and key in before and key != "policy_kwargs"
            else value
        )
    return out


@pytest.mark.parametrize("grid_name", ["reduced_iso.yaml", "paper_full.yaml"])
def test_the_shipped_grids_cells_train_what_they_trained(grid_name) -> None:
    grid = load_grid(ROOT / "train" / "grids" / grid_name)
    checked = 0
    for cell in expand(grid, out="/tmp/relay-recipes"):
        key = f"{grid_name}:{cell.name}/{cell.scenario}/{cell.agents}"
        if cell.seed != 0 or key not in BEFORE:
            continue
        argv = train_command(cell)[1:]
        settings = _resolved(argv)
        assert settings == _merged(BEFORE[key], RETUNED.get(key, {})), key
        # the warm start is the grid's explicit choice, said in the cell's command (issue 30)
        assert ("--warm-start" in argv) == (settings["warm_start"] is not None), key
        assert not any(o.startswith("warm_start") for o in cell.overrides), key
        checked += 1
    assert checked == {"reduced_iso.yaml": 9, "paper_full.yaml": 24}[grid_name]


def test_the_grids_ppo_and_a2c_cells_now_train_from_the_learners_defaults() -> None:
    for name in ("paper_full.yaml", "demo_tiny.yaml"):
        grid = load_grid(ROOT / "train" / "grids" / name)
        cells = [c for c in expand(grid, out="/tmp/relay-recipes") if c.algo in ("ppo", "a2c")]
        assert cells
        for cell in cells[:3]:
            s = _resolved(train_command(cell)[1:])
            assert s["warm_start"] is None and s["action_type"] == "discrete"
            # the learner's own rate (SB3's, or the from-scratch iso K = 1 and 3 entries' 3e-4),
            # never the warm start's fine-tune 5e-5
            assert s["hyperparams"].get("learning_rate", 3e-4) in (3e-4, "lin_3e-4")
