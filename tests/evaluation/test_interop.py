"""marl-eval's JSON and rliable's arrays from small made-up results (expected values by hand)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from relay_gym.evaluation import interop, interop_cli
from relay_gym.evaluation.cli import main as relay_eval_main

HEADER = "idx,K,scenario,policy,R,success,T_del,D_tot,V,budget\n"


def _line(idx: int, K: int, scenario: str, policy: str, success: int, V: float) -> str:
    return f"{idx},{K},{scenario},{policy},3.0,{success},40,1.0,{V!r},2.0\n"


def _write(path: Path, lines: list[str]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER + "".join(lines))
    return path


def _cell(
    tree: Path,
    name: str,
    scenario: str,
    K: int,
    seed: int,
    V: list[float],
    V_base: list[float],
    success: list[int],
    steps: int | None = None,
) -> None:
    label = f"{name}/{scenario}/{K}/{seed}"
    lines = [_line(i, K, scenario, "baseline", 1, v) for i, v in enumerate(V_base)]
    lines += [
        _line(i, K, scenario, label, s, v) for i, (v, s) in enumerate(zip(V, success, strict=True))
    ]
    run = tree / name / scenario / str(K) / str(seed)
    _write(run / "eval" / "results.csv", lines)
    (run / "eval" / "summary.csv").write_text("made up\n")
    if steps is not None:
        (run / "status.json").write_text(json.dumps({"state": "finished", "game_steps": steps}))


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    """Learner "a": seeds 0 and 1 at iso K = 1 and 3; learner "b": seed 0 at iso K = 1 and 3
    and at dir K = 1 (a task "a" lacks); baseline V 1.0, 1.0 at K = 1 and 2.0, 4.0 at K = 3."""
    t = tmp_path / "sweep"
    _cell(t, "a", "iso", 1, 0, [0.5, 1.5], [1.0, 1.0], [1, 1], steps=1000)
    _cell(t, "a", "iso", 1, 1, [1.0, 0.0], [1.0, 1.0], [1, 0])
    _cell(t, "a", "iso", 3, 0, [3.0, 3.0], [2.0, 4.0], [1, 1])
    _cell(t, "a", "iso", 3, 1, [1.5, 0.0], [2.0, 4.0], [1, 0])
    _cell(t, "b", "iso", 1, 0, [2.0, 2.0], [1.0, 1.0], [1, 1])
    _cell(t, "b", "iso", 3, 0, [6.0, 6.0], [2.0, 4.0], [1, 1])
    _cell(t, "b", "dir", 1, 0, [1.0, 1.0], [1.0, 1.0], [1, 1])
    return t


def test_sweep_tree_score_arrays(tree: Path) -> None:
    tasks, scores = interop.score_arrays(interop.load_runs([tree]))
    assert tasks == ["iso_k1", "iso_k3"]  # dir_k1: only "b" played it
    # a, seed 0: K=1 mean V 1.0 / 1.0; K=3 mean V 3.0 / 3.0. Seed 1: 0.5 / 1.0; 0.75 / 3.0.
    np.testing.assert_allclose(scores["V_ratio"]["a"], [[1.0, 1.0], [0.5, 0.25]])
    np.testing.assert_allclose(scores["V_ratio"]["b"], [[2.0, 2.0]])
    np.testing.assert_allclose(scores["success"]["a"], [[1.0, 1.0], [0.5, 0.5]])


def test_marl_eval_json_layout(tree: Path) -> None:
    data = interop.to_marl_eval(interop.load_runs([tree]))
    assert list(data) == ["relay_gym"]
    assert list(data["relay_gym"]) == ["iso_k1", "iso_k3", "dir_k1"]
    run1 = data["relay_gym"]["iso_k3"]["a"]["run_1"]
    assert list(run1) == ["step_0", "absolute_metrics"]  # marl-eval reads the last key as absolute
    assert run1["absolute_metrics"]["value"] == [1.5, 0.0]
    assert run1["absolute_metrics"]["success"] == [1.0, 0.0]
    np.testing.assert_allclose(run1["absolute_metrics"]["value_over_baseline"], [0.5, 0.0])
    assert data["relay_gym"]["iso_k1"]["a"]["run_0"]["step_0"]["step_count"] == 1000
    assert run1["step_0"]["step_count"] == 0  # no status.json


def test_relay_eval_results_are_runs(tmp_path: Path) -> None:
    """Two relay-eval results files, the same labels: each file is a run; the baseline is the
    normaliser, never a learner; a policy's states without a baseline row are left out."""
    one = _write(
        tmp_path / "seed0" / "results.csv",
        [
            _line(0, 3, "iso", "baseline", 1, 2.0),
            _line(1, 3, "iso", "baseline", 1, 2.0),
            _line(0, 3, "iso", "ppo", 1, 1.0),
            _line(1, 3, "iso", "ppo", 1, 2.0),
            _line(2, 3, "iso", "ppo", 0, -9.0),
        ],
    )
    two = _write(
        tmp_path / "seed1" / "results.csv",
        [
            _line(0, 3, "iso", "baseline", 1, 2.0),
            _line(0, 3, "iso", "ppo", 0, 0.0),
        ],
    )
    tasks, scores = interop.score_arrays(interop.load_runs([one.parent, two]))
    assert tasks == ["iso_k3"] and list(scores["V_ratio"]) == ["ppo"]
    np.testing.assert_allclose(scores["V_ratio"]["ppo"], [[0.75], [0.0]])
    np.testing.assert_allclose(scores["success"]["ppo"], [[1.0], [0.0]])


def test_export_round_trip_through_the_command_line(tree: Path, tmp_path: Path) -> None:
    out = tmp_path / "export"
    assert relay_eval_main(["export", str(tree), "--out", str(out)]) == 0
    tasks, scores = interop.load_scores(out / "scores.npz")
    assert tasks == ["iso_k1", "iso_k3"]
    np.testing.assert_allclose(scores["V_ratio"]["a"], [[1.0, 1.0], [0.5, 0.25]])
    data = json.loads((out / "marl_eval.json").read_text())
    assert data["relay_gym"]["dir_k1"]["b"]["run_0"]["absolute_metrics"]["value"] == [1.0, 1.0]


def test_bad_sources_are_refused_in_one_line(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    assert interop_cli.main([str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no results.csv" in err
    only_baseline = _write(tmp_path / "b" / "results.csv", [_line(0, 1, "iso", "baseline", 1, 1.0)])
    with pytest.raises(ValueError, match="no learner"):
        interop.load_runs([only_baseline])


def test_rliable_figures(tree: Path, tmp_path: Path) -> None:
    pytest.importorskip("rliable")
    written = interop.export([tree], tmp_path / "fig", plots=True, reps=50)
    assert [p.name for p in written[2:]] == ["performance_profile.png", "aggregate_intervals.png"]
    assert all(p.stat().st_size > 1000 for p in written[2:])


def test_a_cell_played_at_another_K_is_its_own_learner(tmp_path: Path) -> None:
    # "s" trained at K = 3 and also played at K = 5 (zero-shot); "s" trained at K = 5 as well:
    # at iso_k5 the two are different learners, as in the report, never two runs of one
    t = tmp_path / "sweep"
    lines = [
        _line(0, 3, "iso", "baseline", 1, 2.0),
        _line(0, 3, "iso", "s/iso/3/0", 1, 1.0),
        _line(0, 5, "iso", "baseline", 1, 4.0),
        _line(0, 5, "iso", "s/iso/3/0", 1, 1.0),
    ]
    _write(t / "s" / "iso" / "3" / "0" / "eval" / "results.csv", lines)
    _cell(t, "s", "iso", 5, 0, [3.0], [4.0], [1])
    runs = interop.load_runs([t])
    got = sorted((r.learner, r.task, r.run) for r in runs)
    assert got == [
        ("s", "iso_k3", "0"),
        ("s", "iso_k5", "0"),
        ("s (trained at K=3)", "iso_k5", "0"),
    ]
    by = {(r.learner, r.task): r for r in runs}
    assert float(np.mean(by["s", "iso_k5"].V)) == pytest.approx(3.0)
    assert float(np.mean(by["s (trained at K=3)", "iso_k5"].V)) == pytest.approx(1.0)
