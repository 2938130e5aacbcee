"""The docs' result tables (docs/scripts/results.py) keep a warm-started model out of every
from-scratch column and show its teacher beside it, on the same states and K."""

from __future__ import annotations

import csv
import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
MODELS = {r["file"]: r for r in csv.DictReader((REPO / "models" / "models.csv").open())}


@pytest.fixture(scope="module")
def results():
    spec = importlib.util.spec_from_file_location("results", REPO / "docs/scripts/results.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["results"] = module  # dataclasses look their module up there
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules["results"]
    return module


def _sections(text: str) -> dict[str, list[list[str]]]:
    """The Markdown table rows of ``text`` under each bold heading (``**...**``)."""
    out: dict[str, list[list[str]]] = {}
    heading = ""
    for line in text.splitlines():
        if line.startswith("**"):
            heading = line.split("**")[1]
        elif line.startswith("| ") and not line.startswith("| ---"):
            out.setdefault(heading, []).append([c.strip() for c in line.strip("|").split("|")])
    return out


def _planner_v_success(seed: int, scenario: str, K: int) -> str:
    path = REPO / "docs" / "data" / "planner" / str(seed) / "summary.csv"
    key = (scenario, str(K), "planner")
    rows = csv.DictReader(path.open())
    row = next(r for r in rows if (r["scenario"], r["K"], r["policy"]) == key)
    return f"{float(row['V_mean']):.3f} ({100 * float(row['success_rate']):.1f} %)"


@pytest.mark.parametrize("seed", [20250101, 777])
def test_models_table_keeps_warm_starts_apart_with_their_teacher(results, seed: int) -> None:
    sections = _sections(results.render_models(seed))
    scratch = sections["The learner alone (from scratch):"][1:]
    warm_head, *warm = sections["Warm-started"]
    assert warm_head[-1] == "teacher: V (success)" and len(warm_head) <= 8
    for row in scratch:
        assert MODELS[row[0].split("`")[1]]["recipe"] == "from scratch"
    assert warm, "no warm-started model shown"
    for row in warm:
        model = MODELS[row[0].split("`")[1]]
        expert = model["recipe"].removeprefix("warm start from ")
        assert expert in ("planner", "baseline") and row[-1].startswith(f"{expert}: ")
        if expert == "planner":
            assert row[-1] == f"planner: {_planner_v_success(seed, row[1], int(row[2]))}"


def test_headline_from_scratch_columns_hold_no_warm_started_model(results) -> None:
    sections = _sections(results.render_paper_side_by_side())
    head, *rows = sections["The learner alone (from scratch)"]
    mappo = head.index("ours: MAPPO")
    summary = REPO / "docs" / "data" / "models" / "20250101" / "mappo_iso_K3.csv"
    own = next(r for r in csv.DictReader(summary.open()) if r["policy"] == "models/mappo_iso_K3.pt")
    assert MODELS["mappo_iso_K3.pt"]["recipe"] == "from scratch"
    expected = f"{float(own['V_mean']):.3f} ({100 * float(own['success_rate']):.1f} %)"
    assert next(r for r in rows if r[0] == "3")[mappo] == expected
    # the from-scratch set-mappo model's column: its own summary row at each K
    one = head.index("ours: one set-mappo model for every K")
    summary = REPO / "docs" / "data" / "models" / "20250101" / "mappo_set_iso.set.csv"
    own = next(r for r in csv.DictReader(summary.open())
               if r["policy"] == "models/mappo_set_iso.set.pt" and r["K"] == "7")  # fmt: skip
    assert MODELS["mappo_set_iso.set.pt"]["recipe"] == "from scratch"
    expected = f"{float(own['V_mean']):.3f} ({100 * float(own['success_rate']):.1f} %)"
    assert next(r for r in rows if r[0] == "7")[one] == expected
    warm_head, *warm = sections["Warm-started from the planner"]
    teacher = warm_head.index("teacher: the planner")
    assert next(r for r in warm if r[0] == "5")[teacher] == _planner_v_success(20250101, "iso", 5)


def test_training_cost_names_each_model_recipe(results) -> None:
    rows = _sections(results.render_training_cost())[""][1:]
    assert {r[0].strip("`"): r[1] for r in rows} == {f: m["recipe"] for f, m in MODELS.items()}
