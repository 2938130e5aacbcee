"""relay-sweep without training: grid files, cells, the local scheduler's skip / resume / retry /
stop logic (with the stand-in programs of tests/sweep_stub.py), and the statistics over seeds.

The end-to-end sweeps with relay-train and relay-eval are in tests/sweep/test_sweep_e2e.py.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from relay_gym.evaluation.paper_results import paper_ratios
from relay_gym.evaluation.stats import runs_states_summary
from relay_gym.sweep.cell_state import progress, read_record
from relay_gym.sweep.cells import eval_command, expand, train_command
from relay_gym.sweep.cli import main as sweep_main
from relay_gym.sweep.grid import GridError, load_grid, parse_grid
from relay_gym.sweep.run import plan_lines, run_sweep

STUB = Path(__file__).parents[1] / "sweep_stub.py"
TOOLS = {
    "relay-train": [sys.executable, str(STUB), "train"],
    "relay-eval": [sys.executable, str(STUB), "eval"],
}


def _grid(tmp_path: Path, **over) -> Path:
    doc = {
        "out": str(tmp_path / "out"),
        "algorithms": ["ppo"],
        "scenarios": ["iso"],
        "agents": [1],
        "seeds": [0, 1],
        "steps": 3,
        "eval": {"n_states": 20},
        **over,
    }
    path = tmp_path / "grid.yaml"
    path.write_text(json.dumps(doc))  # JSON is YAML
    return path


def _launches(tmp_path: Path) -> list[list[str]]:
    log = tmp_path / "stub.log"
    return [json.loads(line) for line in log.read_text().splitlines()] if log.exists() else []


def _finished_training(cell) -> None:  # noqa: ANN001 - a Cell
    """What relay-train leaves in a finished run folder (as far as the sweep looks)."""
    cell.run_dir.mkdir(parents=True)
    (cell.run_dir / "status.json").write_text(json.dumps({"state": "finished"}))
    (cell.run_dir / "final_model.zip").write_text("a model")


# ---------------------------------------------------------------------- grid files
def test_grid_expands_to_every_cell_with_its_commands(tmp_path):
    hp = tmp_path / "hp.yaml"
    hp.write_text("n_games: 4\n")
    grid = parse_grid(
        {
            "out": str(tmp_path / "o"),
            "algorithms": [
                {"algo": "mappo", "defaults": "base"},
                {"name": "ppo_game", "algo": "ppo", "view": "game"},
            ],
            "scenarios": ["iso", "dir"],
            "agents": [1, 3],
            "seeds": [0, 1, 2],
            "steps": {"mappo": 100, "ppo_game": 200},
            "hyperparams": {"ppo_game": "hp.yaml"},
            "set": {"mappo": ["n_games=8"], "ppo_game": {"hyperparams.gamma": 0.9}},
            "eval": {"n_states": 50, "seed": 7},
        },
        tmp_path / "grid.yaml",
    )
    cells = expand(grid)
    assert grid.n_cells == len(cells) == 2 * 2 * 2 * 3
    cell = next(c for c in cells if c.key == ("ppo_game", "dir", 3, 2))
    assert cell.run_dir == tmp_path / "o" / "ppo_game" / "dir" / "3" / "2"
    cmd = train_command(cell)
    assert cmd[:2] == ["relay-train", "--algo"] and cmd[2] == "ppo"
    flags = dict(zip(cmd[1::2], cmd[2::2], strict=False))
    assert flags["--steps"] == "200" and flags["--seed"] == "2" and flags["--agents"] == "3"
    assert flags["--view"] == "game" and flags["--hyperparams"] == str(hp.resolve())
    assert cmd[cmd.index("--set") + 1] == "hyperparams.gamma=0.9"
    assert "--resume" not in cmd and "--resume" in train_command(cell, resume=True)
    assert "--defaults" not in cmd  # not given: relay-train's own default (the tuned table)
    ev = eval_command(cell)
    assert ev[ev.index("--policy") + 1] == "ppo_game/dir/3/2"
    assert ev[ev.index("--n-states") + 1] == "50" and ev[ev.index("--seed") + 1] == "7"
    assert ev[ev.index("--out") + 1] == "ppo_game/dir/3/2/eval"
    mappo = next(c for c in cells if c.name == "mappo")
    assert mappo.steps == 100 and mappo.overrides == ("n_games=8",)
    mappo_cmd = train_command(mappo)
    assert mappo_cmd[mappo_cmd.index("--defaults") + 1] == "base"


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"scenarios": ["iso", "moon"]}, "scenarios: got 'moon'"),
        ({"algorithms": ["ppo", "dqn"]}, "algo 'dqn'"),
        ({"algorithms": ["ppo", "ppo"]}, "appear twice"),
        ({"agents": [0]}, "agents: got 0"),
        ({"seeds": [1, 1]}, "appears twice"),
        ({"steps": "many"}, "steps: got 'many'"),
        ({"steps": {"sac": 5}}, "steps: names ['sac'], not in algorithms"),
        ({"hyperparams": {"ppo": "missing.yaml"}}, "file 'missing.yaml' not found"),
        ({"set": {"ppo": ["no_equals_sign"]}}, "an override is 'key=value'"),
        ({"eval": {"n_states": 10, "episodes": 3}}, "eval: got"),
        ({"seedz": [0]}, "unknown keys ['seedz']"),
        ({"algorithms": [{"algo": "ppo", "defaults": "old"}]}, "defaults: got 'old'"),
        (
            {"algorithms": [{"algo": "ppo", "warm_start": "oracle"}]},
            "algorithms[ppo].warm_start: got 'oracle'; allowed: baseline, planner",
        ),
        ({"algorithms": [{"algo": "ppo", "warm_start": True}]}, "warm_start: got True"),
    ],
)
def test_grid_errors_name_the_key(tmp_path, change, message):
    with pytest.raises(GridError, match=None) as info:
        load_grid(_grid(tmp_path, **change))
    assert message in str(info.value) and "grid.yaml" in str(info.value)


def test_grid_warm_start_is_relay_trains_option(tmp_path):
    grid = parse_grid({"out": str(tmp_path / "o"), "scenarios": ["iso"], "agents": [3],
                       "seeds": [0], "steps": 100,
                       "algorithms": [{"name": "ppo_pl", "algo": "ppo", "warm_start": "planner"},
                                      {"name": "a2c_bc", "algo": "a2c", "warm_start": "baseline"},
                                      "ppo"]},
                      tmp_path / "grid.yaml")  # fmt: skip
    pl, bc, scratch = expand(grid)
    assert (pl.warm_start, bc.warm_start, scratch.warm_start) == ("planner", "baseline", None)
    assert train_command(pl) == [
        "relay-train", "--algo", "ppo", "--scenario", "iso", "--agents", "3", "--steps", "100",
        "--seed", "0", "--out", str(tmp_path / "o" / "ppo_pl" / "iso" / "3" / "0"),
        "--warm-start", "planner", "--no-progress"]  # fmt: skip
    cmd = train_command(bc, resume=True)  # a resume says it too (relay-train checks it)
    assert cmd[cmd.index("--warm-start") + 1] == "baseline" and cmd[-1] == "--resume"
    assert "--warm-start" not in train_command(scratch)


def test_grid_missing_keys_and_bad_yaml(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("algorithms: [ppo\n")
    with pytest.raises(GridError, match="not valid YAML"):
        load_grid(bad)
    bad.write_text("algorithms: [ppo]\n")
    with pytest.raises(GridError, match=r"missing keys \['scenarios', 'agents', 'seeds', 'st"):
        load_grid(bad)


def test_cli_bad_grid_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("algorithms: [ppo]\n")
    with pytest.raises(SystemExit) as info:
        sweep_main([str(bad)])
    assert info.value.code == 2
    assert "relay-sweep: error: grid" in capsys.readouterr().err


def test_shipped_grids_parse():
    root = Path(__file__).resolve().parents[2] / "train" / "grids"
    full = load_grid(root / "paper_full.yaml")
    assert set(full.scenarios) == {"iso", "iso-jam", "dir", "dir-jam"}
    assert full.agents == tuple(range(1, 10)) and len(full.seeds) == 5
    assert {a.algo for a in full.algorithms} == {
        "ppo", "a2c", "sac", "td3", "mappo", "maddpg", "ippo", "masac",
    }  # fmt: skip
    reduced = load_grid(root / "reduced_iso.yaml")
    assert reduced.scenarios == ("iso",) and reduced.agents == (1, 3, 5)
    assert len(reduced.seeds) == 3 and len(reduced.algorithms) == 3
    # both ran (or are to run) with the first round's defaults: MAPPO from scratch with the aids
    assert all(a.defaults == "base" for a in reduced.algorithms)
    # the reduced study's PPO is warm-started from the planner by the grid's own key
    assert [(a.name, a.warm_start, a.overrides) for a in reduced.algorithms] == [
        ("mappo", None, ()), ("ppo_slot", "planner", ()), ("maddpg", None, ())]  # fmt: skip
    assert {a.algo for a in full.algorithms if a.defaults == "base"} == {"mappo", "ippo"}


# ---------------------------------------------------------------------- scheduler (stubs)
def test_sweep_runs_each_cell_once_and_a_second_sweep_runs_nothing(stub_env):
    grid = load_grid(_grid(stub_env, seeds=[0, 1, 2]))
    first = run_sweep(grid, max_concurrent=2, progress_bar=False, tools=TOOLS)
    assert first.count("finished") == 3 and first.trained == 3 and first.skipped == 0
    calls = _launches(stub_env)
    assert sorted(c[0] for c in calls) == ["eval"] * 3 + ["train"] * 3
    assert all("--resume" not in c for c in calls)
    for cell in expand(grid):
        assert progress(cell) == "finished"
        assert read_record(cell)["state"] == "finished"
    record = json.loads((stub_env / "out" / "sweep.json").read_text())
    assert record["ran"] == 3 and set(record["cells"].values()) == {"finished"}
    second = run_sweep(grid, progress_bar=False, tools=TOOLS)
    assert second.skipped == 3 and second.results == [] and second.trained == 0
    assert len(_launches(stub_env)) == 6  # nothing started


def test_interrupted_run_is_resumed_and_unfinished_eval_rerun(stub_env):
    grid = load_grid(_grid(stub_env))
    c0, c1 = expand(grid)
    (c0.run_dir / "checkpoints").mkdir(parents=True)  # a run cut off after a checkpoint
    (c0.run_dir / "config.yaml").write_text("settings: {}\n")
    (c0.run_dir / "checkpoints" / "step_000000000002.zip").write_text("")
    _finished_training(c1)  # training finished, evaluation not
    assert (progress(c0), progress(c1)) == ("resume", "evaluate")
    summary = run_sweep(grid, max_concurrent=1, progress_bar=False, tools=TOOLS)
    assert summary.count("finished") == 2
    calls = _launches(stub_env)
    trains = [c for c in calls if c[0] == "train"]
    assert len(trains) == 1 and "--resume" in trains[0]
    assert trains[0][trains[0].index("--out") + 1] == str(c0.run_dir)
    assert sum(c[0] == "eval" for c in calls) == 2
    # the stub resumed from step 2: only step 3 written anew, the old checkpoint kept
    assert sorted(p.name for p in (c0.run_dir / "checkpoints").iterdir())[-1].endswith("3.zip")


def test_run_without_checkpoint_is_restarted_in_place(stub_env):
    # relay-train replaces its own run that never reached a checkpoint: nothing is moved aside,
    # so reruns after failures before the first checkpoint (a full disk) add no folders
    grid = load_grid(_grid(stub_env, seeds=[0]))
    (cell,) = expand(grid)
    (cell.run_dir / "checkpoints").mkdir(parents=True)
    (cell.run_dir / "config.yaml").write_text("settings: {}\n")  # started, no checkpoint
    (cell.run_dir / "checkpoints" / "step_000000000504.partial.zip").write_text("")  # half one
    assert progress(cell) == "restart"
    assert run_sweep(grid, progress_bar=False, tools=TOOLS).count("finished") == 1
    assert sorted(p.name for p in cell.run_dir.parent.iterdir() if p.is_dir()) == ["0"]
    train = next(c for c in _launches(stub_env) if c[0] == "train")
    assert "--resume" not in train


def test_folder_of_other_files_is_moved_aside_and_restarted(stub_env):
    grid = load_grid(_grid(stub_env, seeds=[0]))
    (cell,) = expand(grid)
    cell.run_dir.mkdir(parents=True)
    (cell.run_dir / "notes.txt").write_text("not a run")  # relay-train would refuse it
    assert progress(cell) == "restart"
    assert run_sweep(grid, progress_bar=False, tools=TOOLS).count("finished") == 1
    assert (cell.run_dir.parent / "0.abandoned-1" / "notes.txt").read_text() == "not a run"


def test_failed_cell_is_retried_once_and_keeps_its_error(stub_env, monkeypatch):
    flag = stub_env / "fail"
    flag.write_text("always")
    monkeypatch.setenv("STUB_FAIL", str(flag))
    grid = load_grid(_grid(stub_env, seeds=[0]))
    summary = run_sweep(grid, progress_bar=False, tools=TOOLS)
    (result,) = summary.results
    assert result["state"] == "failed"
    assert len([c for c in _launches(stub_env) if c[0] == "train"]) == 2  # tried twice
    record = read_record(expand(grid)[0])
    assert record["state"] == "failed" and len(record["errors"]) == 2
    assert record["errors"][0]["rc"] == 3 and "failing on purpose" in record["errors"][0]["tail"]
    flag.write_text("once")  # the next sweep: fails once, the retry passes
    again = run_sweep(grid, progress_bar=False, tools=TOOLS)
    assert again.results[0]["state"] == "finished"
    assert len(read_record(expand(grid)[0])["errors"]) == 1


def test_one_failing_cell_does_not_stop_the_grid(stub_env, monkeypatch):
    flag = stub_env / "fail"
    monkeypatch.setenv("STUB_FAIL", str(flag))
    grid = load_grid(_grid(stub_env, seeds=[0, 1]))
    c0, c1 = expand(grid)
    flag.write_text("always")
    # c1 finished already except its evaluation: only c0 trains, and fails
    _finished_training(c1)
    summary = run_sweep(grid, max_concurrent=1, progress_bar=False, tools=TOOLS)
    states = {tuple(r["key"]): r["state"] for r in summary.results}
    assert states == {c0.key: "failed", c1.key: "finished"}


def test_dry_run_starts_nothing(stub_env, capsys):
    path = _grid(stub_env)
    assert sweep_main([str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert out.count("relay-train --algo ppo") == 2 and "relay-eval --policy ppo/iso/1/1" in out
    assert not (stub_env / "out").exists() and _launches(stub_env) == []
    assert next(plan_lines(expand(load_grid(path)))) == "# ppo iso K=1 seed=0: new"


_KILL_SCRIPT = textwrap.dedent(
    """
    import sys
    from relay_gym.sweep.grid import load_grid
    from relay_gym.sweep.run import SweepInterrupted, run_sweep
    stub = sys.argv[2]
    tools = {"relay-train": [sys.executable, stub, "train"],
             "relay-eval": [sys.executable, stub, "eval"]}
    try:
        run_sweep(load_grid(sys.argv[1]), max_concurrent=1, progress_bar=False, tools=tools)
    except SweepInterrupted as exc:
        sys.exit(128 + exc.signum)
    """
)


def test_sigterm_stops_the_sweep_and_the_next_one_resumes_without_retraining(stub_env):
    path = _grid(stub_env, steps=200)
    grid = load_grid(path)
    c0, c1 = expand(grid)
    env = {**os.environ, "STUB_STEP_S": "0.01"}  # 2 s of training per cell
    proc = subprocess.Popen([sys.executable, "-c", _KILL_SCRIPT, str(path), str(STUB)], env=env)
    try:
        deadline = time.monotonic() + 60
        while not (progress(c0) == "finished" and progress(c1) == "resume"):
            assert time.monotonic() < deadline and proc.poll() is None, "sweep did not get there"
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=30) == 128 + signal.SIGTERM
    finally:
        if proc.poll() is None:
            proc.kill()
    assert read_record(c1)["state"] == "interrupted" and read_record(c1)["errors"] == []
    assert json.loads((c1.run_dir / "status.json").read_text())["state"] == "interrupted"
    n_before = len(_launches(stub_env))
    summary = run_sweep(grid, progress_bar=False, tools=TOOLS)
    assert summary.skipped == 1 and summary.count("finished") == 1
    new = _launches(stub_env)[n_before:]
    assert [c[0] for c in new] == ["train", "eval"]
    assert "--resume" in new[0] and new[0][new[0].index("--out") + 1] == str(c1.run_dir)


# ---------------------------------------------------------------------- statistics over seeds
def test_runs_states_point_estimates_by_hand():
    # 2 seeds x 4 states; baseline V per state
    V = np.array([[1.0, 2.0, 3.0, 4.0], [0.0, 2.0, 2.0, 8.0]])
    ok = np.array([[1, 1, 1, 0], [1, 0, 1, 1]], dtype=float)
    base = np.array([1.0, 1.0, 3.0, 5.0])
    s = runs_states_summary(V, ok, base, n_resamples=200)
    assert s["V_mean"] == pytest.approx(22 / 8)
    assert s["success"] == pytest.approx(6 / 8)
    assert s["V_base"] == pytest.approx(2.5) and s["V_ratio"] == pytest.approx(2.75 / 2.5)
    # seed means 2.5 and 3.0: the IQM of two values is their mean
    assert s["V_iqm"] == pytest.approx(2.75)
    # wins: seed 0: state 1 (2 > 1), tie in state 0 and 2; seed 1: states 1 and 3 win
    assert s["prob_improvement"] == pytest.approx((1 + 0.5 + 0.5 + 2) / 8)
    for key in ("success", "V_mean", "V_iqm", "V_ratio", "prob_improvement"):
        assert s[f"{key}_lo"] <= s[key] <= s[f"{key}_hi"]


def test_runs_states_intervals_from_seeds_alone():
    # V constant within each seed: states add nothing; the mean over 2 resampled seeds takes
    # 0, 0.5, 1 with probabilities 1/4, 1/2, 1/4, so the 95% interval is [0, 1]
    V = np.repeat([[0.0], [1.0]], 50, axis=1)
    s = runs_states_summary(V, np.ones_like(V), np.full(50, 1.0), n_resamples=2000, seed=3)
    assert (s["V_mean_lo"], s["V_mean"], s["V_mean_hi"]) == pytest.approx((0.0, 0.5, 1.0))
    # one seed: only the states vary, and a constant sample has a zero-width interval
    one = runs_states_summary(np.full((1, 30), 0.7), np.ones((1, 30)), np.full(30, 0.7))
    assert (one["V_mean_lo"], one["V_mean_hi"]) == pytest.approx((0.7, 0.7))
    assert one["prob_improvement"] == 0.5  # every state a tie


def test_runs_states_interval_width_follows_the_state_spread():
    # one seed, N states of spread sd: the 95% interval of the mean is about 2 * 1.96 sd/sqrt(N)
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 1.0, size=(1, 4000))
    s = runs_states_summary(x, np.ones_like(x), np.zeros(4000), n_resamples=2000)
    width = s["V_mean_hi"] - s["V_mean_lo"]
    assert width == pytest.approx(2 * 1.96 * x.std() / np.sqrt(4000), rel=0.1)
    assert np.isnan(s["V_ratio"])  # the baseline's mean V is 0: no ratio


def test_runs_states_rejects_bad_shapes():
    with pytest.raises(ValueError, match="V_base"):
        runs_states_summary(np.zeros((2, 3)), np.zeros((2, 3)), np.zeros(4))
    with pytest.raises(ValueError, match="success"):
        runs_states_summary(np.zeros((2, 3)), np.zeros((3, 2)), np.zeros(3))


def test_paper_ratios_from_the_published_table():
    pts = dict(paper_ratios("MAPPO", "iso"))
    assert pts[1] == pytest.approx(0.849 / 0.878) and pts[9] == pytest.approx(7.009 / 8.644)
    assert [k for k, _ in paper_ratios("MAPPO", "dir")] == [3, 5, 7]
    assert paper_ratios("MADDPG", "dir") == []
    assert [k for k, _ in paper_ratios("MADDPG", "iso-jam")] == [1, 3, 5]


def test_a_second_sweep_on_the_same_tree_is_refused(stub_env):
    from relay_gym.sweep.run import TreeLock

    grid = load_grid(_grid(stub_env))
    root = stub_env / "out"
    root.mkdir()
    with TreeLock(root):
        with pytest.raises(ValueError, match="another relay-sweep .* is running"):
            run_sweep(grid, progress_bar=False, tools=TOOLS)
    assert _launches(stub_env) == []
    assert run_sweep(grid, progress_bar=False, tools=TOOLS).count("finished") == 2


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_sigkill_of_the_sweep_stops_its_commands(stub_env):
    path = _grid(stub_env, steps=100_000, seeds=[0])  # a stand-in run that never ends by itself
    (cell,) = expand(load_grid(path))
    env = {**os.environ, "STUB_STEP_S": "0.01"}
    proc = subprocess.Popen([sys.executable, "-c", _KILL_SCRIPT, str(path), str(STUB)], env=env)
    try:
        deadline = time.monotonic() + 60
        while progress(cell) != "resume":
            assert time.monotonic() < deadline and proc.poll() is None, "training did not start"
            time.sleep(0.05)
        proc.kill()  # no handler runs: only the kernel's parent-death signal reaches the stub
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    status = cell.run_dir / "status.json"
    deadline = time.monotonic() + 20
    while not status.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert json.loads(status.read_text())["state"] == "interrupted"
