"""The ``recipe`` column of ``models/models.csv`` (train/ship_models.py): how each shipped model
was trained, from its command's ``--warm-start``, agreeing with its file name and its metadata."""

from __future__ import annotations

import csv
import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_SPEC = importlib.util.spec_from_file_location("ship_models", ROOT / "train" / "ship_models.py")
ship_models = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(ship_models)
ROWS = list(csv.DictReader((ROOT / "models" / "models.csv").open(newline="")))


@pytest.mark.parametrize(
    ("command", "expected"),
    [
        ("relay-train --algo mappo --agents 3 --out runs/a", "from scratch"),
        ("relay-train --algo mappo --warm-start planner --agents 3", "warm start from planner"),
        ("relay-train --algo ppo --warm-start=baseline", "warm start from baseline"),
        ("relay-train --algo ppo --set warm_start=null", "from scratch"),
    ],
)
def test_command_recipe_reads_the_warm_start_option(command: str, expected: str) -> None:
    assert ship_models.command_recipe(command) == expected


def test_command_recipe_refuses_an_option_without_its_expert() -> None:
    with pytest.raises(ValueError, match="--warm-start without an expert"):
        ship_models.command_recipe("relay-train --algo ppo --warm-start")


def test_row_recipe_refuses_a_command_the_metadata_contradicts() -> None:
    meta = {"extra": {"warm_start": {"expert": "planner"}}}
    with pytest.raises(ValueError, match="the model's metadata 'warm start from planner'"):
        ship_models.row_recipe("relay-train --algo ppo", meta)


@pytest.mark.parametrize("row", ROWS, ids=[r["file"] for r in ROWS])
def test_each_row_recipe_matches_its_command_name_and_metadata(row: dict[str, str]) -> None:
    words = row["command"].split()
    expert = words[words.index("--warm-start") + 1] if "--warm-start" in words else None
    if row["file"].startswith("set_") or "_pl_" in row["file"]:
        assert expert == "planner"
    elif "_bc_" in row["file"]:
        assert expert == "baseline"
    else:
        assert expert is None
    assert row["recipe"] == (f"warm start from {expert}" if expert else "from scratch")
    meta_name = row["file"].rsplit(".", 1)[0] + ".meta.json"
    meta = json.loads((ROOT / "models" / meta_name).read_text())
    recorded = meta.get("warm_start", (meta.get("extra") or {}).get("warm_start", "absent"))
    if recorded != "absent":
        assert (recorded or {}).get("expert") == expert


@pytest.mark.parametrize(
    ("meta", "expected"),
    [
        ({"n_agents": 5}, "5"),
        ({"n_agents_seen": [3, 1, 2, 4, 5, 6, 7, 8, 9]}, "1-9"),  # a set model's stage K
        ({"n_agents_seen": [1, 3, 5, 7, 9]}, "1 3 5 7 9"),
        ({"n_agents_seen": [1, 2]}, "1 2"),
    ],
)
def test_the_k_column_names_what_the_model_was_trained_on(meta: dict, expected: str) -> None:
    assert ship_models.trained_agents(meta) == expected
