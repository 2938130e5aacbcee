"""results.csv's ``recipe`` column (issue 30): each state's line says how its policy's model was
trained (the metadata's recipe; empty for a policy that is no model), and a file written before
the column is still read, resumed and, when the run completes, given the column."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from relay_gym.evaluation import cli as eval_cli
from relay_gym.evaluation.results import (
    RESULT_COLUMNS,
    RESULTS_HEADER,
    ResultsFile,
    format_rows,
    read_results,
)
from relay_gym.evaluation.scaling import read_many

REPO = Path(__file__).resolve().parents[2]
MODEL_K5 = REPO / "models" / "mappo_iso_K5.pt"  # a shipped MAPPO actor: iso, K = 5
OLD_HEADER = "idx,K,scenario,policy,R,success,T_del,D_tot,V,budget"
#: two hand-made lines of the columns before the recipe (state 0 delivered, state 1 not)
OLD_LINES = ["0,3,iso,m,4.0,1,12,5.0,1.5,2.0", "1,3,iso,m,3.0,0,40,2.5,0.0,1.75"]


def test_the_header_is_the_old_columns_then_recipe() -> None:
    assert ",".join(RESULT_COLUMNS) == OLD_HEADER
    assert RESULTS_HEADER == (*OLD_HEADER.split(","), "recipe")


def test_an_older_file_reads_with_an_empty_recipe(tmp_path) -> None:
    old = tmp_path / "old.csv"
    old.write_text(OLD_HEADER + "\n" + "\n".join(OLD_LINES) + "\n")
    new = tmp_path / "new.csv"
    new.write_text(",".join(RESULTS_HEADER) + "\n0,3,iso,s,4.0,1,10,4.0,2.25,2.0,from scratch\n")
    t = read_results(old)
    assert t["recipe"].tolist() == ["", ""] and t["idx"].tolist() == [0, 1]
    np.testing.assert_allclose(t["V"], [1.5, 0.0])
    assert t["success"].tolist() == [True, False] and t["T_del"].tolist() == [12, 40]
    # the two kinds together (relay-eval plot scaling --results OLD NEW)
    both = read_many([old, new])
    assert both["policy"].tolist() == ["m", "m", "s"]
    assert both["recipe"].tolist() == ["", "", "from scratch"]
    np.testing.assert_allclose(both["V"], [1.5, 0.0, 2.25])


def test_an_older_file_is_appended_to_as_it_is_then_rewritten_with_the_recipe(tmp_path) -> None:
    path = tmp_path / "results.csv"
    path.write_text(OLD_HEADER + "\n" + OLD_LINES[1] + "\n")
    results = ResultsFile(path, {"m": "warm start from planner"})
    assert results.columns == tuple(OLD_HEADER.split(",")) and results.done == {("iso", 3, "m", 1)}
    metrics = {"success": np.array([True]), "T_del": np.array([12]), "D_tot": np.array([5.0]),
               "V": np.array([1.5]), "budget": np.array([2.0])}  # fmt: skip
    assert results.append(format_rows("iso", 3, "m", np.array([0]), np.array([4.0]), metrics)) == 1
    # while the run goes on, the file keeps its own columns (a second cut leaves it readable)
    assert path.read_text().splitlines() == [OLD_HEADER, OLD_LINES[1], OLD_LINES[0]]
    results.write_sorted()  # the run completed: sorted, and every line says its recipe
    assert path.read_text().splitlines() == [
        OLD_HEADER + ",recipe",
        OLD_LINES[0] + ",warm start from planner",
        OLD_LINES[1] + ",warm start from planner",
    ]
    # reopened, the file is a current one; a label without a recipe gets an empty field
    again = ResultsFile(path)
    assert again.columns == RESULTS_HEADER and len(again.done) == 2
    again.append(format_rows("iso", 3, "baseline", np.array([0]), np.array([4.0]), metrics))
    assert path.read_text().splitlines()[-1] == "0,3,iso,baseline,4.0,1,12,5.0,1.5,2.0,"


def test_a_recipe_a_csv_field_cannot_hold_is_refused(tmp_path) -> None:
    results = ResultsFile(tmp_path / "results.csv", {"m": "warm start from a,b"})
    metrics = {k: np.zeros(1) for k in ("success", "T_del", "D_tot", "V", "budget")}
    with pytest.raises(ValueError, match="recipe 'warm start from a,b' of 'm' must not contain"):
        results.append(format_rows("iso", 1, "m", np.array([0]), np.array([2.0]), metrics))


def _rows(path: Path) -> dict[tuple[str, str], dict[str, str]]:
    with open(path, newline="") as fh:
        return {(Path(r["policy"]).stem, r["idx"]): r for r in csv.DictReader(fh)}


def test_a_cut_off_older_run_folder_resumes_and_gains_the_column(tmp_path) -> None:
    model = tmp_path / "student.pt"
    shutil.copyfile(MODEL_K5, model)
    meta = json.loads(MODEL_K5.with_suffix(".meta.json").read_text())
    meta["warm_start"] = {"expert": "planner"}
    model.with_suffix(".meta.json").write_text(json.dumps(meta))
    argv = ["--policy", str(model), "--n-states", "3", "--no-progress"]
    ref = tmp_path / "ref"
    assert eval_cli.main([*argv, "--out", str(ref)]) == 0
    # the same folder as an older relay-eval left it: no recipe column, cut off after 4 lines
    lines = (ref / "results.csv").read_text().splitlines()
    assert lines[0] == OLD_HEADER + ",recipe" and len(lines) == 1 + 2 * 3
    old = tmp_path / "old"
    old.mkdir()
    shutil.copyfile(ref / "run.json", old / "run.json")
    kept = [line.rsplit(",", 1)[0] for line in lines[1:5]]
    (old / "results.csv").write_text(OLD_HEADER + "\n" + "\n".join(kept) + "\n")
    assert eval_cli.main([*argv, "--out", str(old)]) == 0
    got, want = _rows(old / "results.csv"), _rows(ref / "results.csv")
    assert set(got) == set(want) and len(got) == 6
    for key, row in got.items():
        assert row["recipe"] == ("" if key[0] == "baseline" else "warm start from planner")
        for col in ("R", "V", "D_tot", "budget"):
            assert float(row[col]) == pytest.approx(float(want[key][col]), rel=1e-12)
        assert (row["success"], row["T_del"]) == (want[key]["success"], want[key]["T_del"])
