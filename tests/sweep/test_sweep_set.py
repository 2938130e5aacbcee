"""relay-sweep with a team-size-invariant algorithm: a grid names set-mappo with its stage K
(``hyperparams.stage_agents``) and ``eval_agents``, the local backend trains the cell with the
real relay-train and evaluates it with the real relay-eval at every K of ``eval_agents``."""

from __future__ import annotations

import csv
import json

import pytest

from relay_gym.evaluation.results import read_results
from relay_gym.sweep.cell_state import has_checkpoint, inspect, progress
from relay_gym.sweep.cells import eval_command, expand
from relay_gym.sweep.cli import main as sweep_main
from relay_gym.sweep.grid import GridError, load_grid, parse_grid
from relay_gym.sweep.run import run_sweep

# 4 games x 4 steps = 16 game steps per iteration, stages of 16 (K = 1, then 2): 32 in all
TINY = ["n_games=4", "hyperparams.stage_agents=[1,2]", "hyperparams.stage_steps=16",
        "hyperparams.n_steps=4", "hyperparams.minibatches=2", "hyperparams.epochs=1",
        "hyperparams.hidden=8", "hyperparams.embed=8", "eval.n_states=4",
        "warm_start=null"]  # fmt: skip
N_STATES = 5


def _grid(out, **entry) -> dict:  # noqa: ANN001 - a Path
    return {
        "out": str(out),
        "algorithms": [{"algo": "set-mappo", "set": TINY, **entry}],
        "scenarios": ["iso"], "agents": [2], "seeds": [0], "steps": 32,
        "eval": {"n_states": N_STATES},
    }  # fmt: skip


def test_grid_names_set_mappo_and_its_eval_agents(tmp_path) -> None:
    grid = parse_grid(_grid(tmp_path / "o", eval_agents=[1, 3, 12]), tmp_path / "g.yaml")
    (cell,) = expand(grid)
    assert (cell.algo, cell.agents, cell.eval_agents) == ("set-mappo", 2, (1, 3, 12))
    ev = eval_command(cell)
    assert ev[ev.index("--agents") + 1 : ev.index("--n-states")] == ["1", "3", "12"]
    # without eval_agents the cell's own K, as for every other algorithm
    (plain,) = expand(parse_grid(_grid(tmp_path / "o"), tmp_path / "g.yaml"))
    ev = eval_command(plain)
    assert ev[ev.index("--agents") + 1 : ev.index("--n-states")] == ["2"]
    with pytest.raises(GridError, match=r"eval_agents: got 0"):
        parse_grid(_grid(tmp_path / "o", eval_agents=[0]), tmp_path / "g.yaml")
    # a set run's actor checkpoint counts as a checkpoint (the sweep resumes, not restarts)
    (cell.run_dir / "checkpoints").mkdir(parents=True)
    assert not has_checkpoint(cell)
    (cell.run_dir / "checkpoints" / "step_000000000016.set.pt").write_bytes(b"x")
    assert has_checkpoint(cell)


def test_local_sweep_trains_set_mappo_and_evaluates_it_at_several_k(tmp_path) -> None:
    pytest.importorskip("torch")
    pytest.importorskip("tensorboard")
    path = tmp_path / "grid.yaml"
    path.write_text(json.dumps(_grid(tmp_path / "out", eval_agents=[1, 2, 3])))
    grid = load_grid(path)
    summary = run_sweep(grid, backend="local", max_concurrent=1, progress_bar=False)
    assert summary.count("finished") == 1 and summary.trained == 1, summary.results
    (cell,) = expand(grid)
    assert progress(cell) == "finished"
    status = json.loads((cell.run_dir / "status.json").read_text())
    assert (status["state"], status["game_steps"]) == ("finished", 32)
    assert status["frames_per_k"] == {"1": 16, "2": 16}
    table = read_results(cell.eval_dir / "results.csv")
    mine = table["policy"] == cell.rel
    for K in (1, 2, 3):  # the model at every K of eval_agents, the baseline beside it
        assert (mine & (table["K"] == K)).sum() == N_STATES
        assert ((table["policy"] == "baseline") & (table["K"] == K)).sum() == N_STATES
    # the report has a row per evaluated K, the K of the stages (1, 2) marked as trained on
    report = tmp_path / "report"
    assert sweep_main(["report", str(grid.out), "--report-dir", str(report),
                       "--bootstrap", "50"]) == 0  # fmt: skip
    with open(report / "report.csv") as fh:
        rows = list(csv.DictReader(fh))
    keys = ("algorithm", "cell_K", "K", "trained_K", "zero_shot", "n_states")
    assert [tuple(r[k] for k in keys) for r in rows] == [
        ("set-mappo", "2", "1", "1 2", "no", str(N_STATES)),
        ("set-mappo", "2", "2", "1 2", "no", str(N_STATES)),
        ("set-mappo", "2", "3", "1 2", "yes", str(N_STATES)),
    ]
    # the zero-shot row's V mean is the model's mean V at K = 3 in the cell's results
    assert float(rows[2]["V_mean"]) == pytest.approx(table["V"][mine & (table["K"] == 3)].mean())


def test_play_best_evaluates_each_runs_best_model_and_the_report_says_so(tmp_path) -> None:
    pytest.importorskip("torch")
    pytest.importorskip("tensorboard")
    with pytest.raises(GridError, match=r"play: got 'newest'; allowed: final, best"):
        parse_grid(_grid(tmp_path / "o", play="newest"), tmp_path / "g.yaml")
    path = tmp_path / "grid.yaml"
    # held-out evaluations every 16 game steps: a best model is written during the run
    path.write_text(json.dumps(_grid(tmp_path / "out", play="best", set=[*TINY, "eval.every=16"])))
    grid = load_grid(path)
    (cell,) = expand(grid)
    ev = eval_command(cell)
    assert ev[ev.index("--run-model") + 1] == "best"
    summary = run_sweep(grid, backend="local", max_concurrent=1, progress_bar=False)
    assert summary.count("finished") == 1, summary.results
    best = cell.run_dir / "best_model.set.pt"
    assert best.is_file() and (cell.run_dir / "final_model.set.pt").is_file()
    played = json.loads((cell.eval_dir / "run.json").read_text())["policies"][cell.rel]
    assert played["path"] == str(best.resolve())
    assert progress(cell) == "finished"
    report = tmp_path / "report"
    assert sweep_main(["report", str(grid.out), "--report-dir", str(report),
                       "--bootstrap", "50"]) == 0  # fmt: skip
    with open(report / "report.csv") as fh:
        assert [r["played"] for r in csv.DictReader(fh)] == ["best"]
    assert "| set-mappo (best model) | iso | 2 |" in (report / "report.md").read_text()
    # the same run under play: final is an evaluation of another file: evaluated anew
    (final_cell,) = expand(load_grid_text(tmp_path, _grid(tmp_path / "out")))
    assert progress(final_cell) == "reevaluate"
    # a finished run without a best model cannot be played by it: one line, not a guess
    best.rename(best.with_name("kept.set.pt"))
    state = inspect(cell)
    assert state.state == "broken" and "best_model.* is missing" in state.reason


def load_grid_text(folder, data: dict):  # noqa: ANN001, ANN201 - a Path, a Grid
    path = folder / "grid_final.yaml"
    path.write_text(json.dumps(data))
    return load_grid(path)
