"""relay-sweep for a study run over many sessions: ``steps`` per K in grid files, ``--only``
to run some of the cells this time, and a cell whose files were committed to git without its
checkpoints (a "landed" cell) counted as finished and skipped. The stand-in programs of
tests/sweep_stub.py do the training and the evaluation."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from relay_gym.sweep.cell_state import inspect, progress
from relay_gym.sweep.cells import expand, train_command
from relay_gym.sweep.cli import main as sweep_main
from relay_gym.sweep.grid import GridError, load_grid
from relay_gym.sweep.report_cells import plan_cells
from relay_gym.sweep.run import grid_plan, run_sweep
from relay_gym.sweep.selection import parse_only
from relay_gym.sweep.settings_check import resolve_grid_settings
from tests.sweep.test_sweep import TOOLS, _grid, _launches


def _steps_of(grid) -> dict[tuple, int]:  # noqa: ANN001 - a Grid
    return {(c.name, c.agents): c.steps for c in expand(grid) if c.seed == 0}


# ---------------------------------------------------------------------- steps per K
def test_steps_per_k_at_the_top_level_and_in_an_entry(tmp_path) -> None:
    algos = ["ppo", {"name": "a2c_k", "algo": "a2c", "steps": {1: 4, 2: 6}}]
    grid = load_grid(_grid(tmp_path, algorithms=algos, agents=[1, 2], seeds=[0],
                           steps={"ppo": {"1": 3, "2": 5}, "a2c_k": 9}))  # fmt: skip
    # the entry's own steps win over the top level's (JSON's keys are text: "1" is K = 1)
    assert _steps_of(grid) == {("ppo", 1): 3, ("ppo", 2): 5, ("a2c_k", 1): 4, ("a2c_k", 2): 6}
    cmd = train_command(next(c for c in expand(grid) if c.key == ("ppo", "iso", 2, 0)))
    assert cmd[cmd.index("--steps") + 1] == "5"
    # sweep.json's plan keeps the steps per K, and the report's cells read them back
    plan = json.loads(json.dumps(grid_plan(grid)))
    assert plan["algorithms"][0]["steps"] == {"1": 3, "2": 5}
    cells = plan_cells(tmp_path / "out", plan)
    assert {(c.name, c.agents): c.steps for c in cells} == _steps_of(grid)
    # one number per algorithm, as before
    plain = load_grid(_grid(tmp_path, agents=[1, 2], steps={"ppo": 7}))
    assert set(_steps_of(plain).values()) == {7}


@pytest.mark.parametrize(
    "steps,message",
    [
        ({"ppo": {1: 3}}, "steps.ppo: no steps for K = 2; give every K of agents (1, 2)"),
        ({"ppo": {1: 3, "two": 5}}, "steps.ppo: key 'two'; a mapping of steps per K"),
        ({"ppo": {1: 3, 2: 0}}, "steps.ppo.2: got 0; must be an integer >= 1"),
    ],
)
def test_steps_per_k_missing_or_bad_is_refused_in_one_line(tmp_path, steps, message) -> None:
    path = _grid(tmp_path, agents=[1, 2], steps=steps)
    with pytest.raises(GridError) as exc:
        load_grid(path)
    assert message in str(exc.value) and str(path) in str(exc.value)
    assert "\n" not in str(exc.value)


def test_an_entrys_own_steps_per_k_name_its_key(tmp_path) -> None:
    path = _grid(tmp_path, agents=[1, 3], algorithms=[{"algo": "ppo", "steps": {3: 10}}])
    with pytest.raises(GridError, match=r"algorithms\[ppo\]\.steps: no steps for K = 1"):
        load_grid(path)


def test_a_sweep_with_steps_per_k_trains_each_k_its_steps(stub_env) -> None:
    grid = load_grid(_grid(stub_env, agents=[1, 2], seeds=[0], steps={"ppo": {1: 2, 2: 4}}))
    assert run_sweep(grid, progress_bar=False, tools=TOOLS).count("finished") == 2
    for cell in expand(grid):
        config = json.loads((cell.run_dir / "config.yaml").read_text())  # JSON is YAML
        assert config["settings"]["steps"] == {1: 2, 2: 4}[cell.agents]
        assert progress(cell) == "finished"


# ---------------------------------------------------------------------- --only
def test_only_selects_cells_and_leaves_the_others_untouched(stub_env) -> None:
    grid = load_grid(_grid(stub_env, agents=[1, 2, 3], seeds=[0, 1]))  # 6 cells
    only = parse_only(["K=1,3", "seed=1"], grid)  # K in {1, 3} and seed 1: 2 cells
    summary = run_sweep(grid, progress_bar=False, tools=TOOLS, only=only)
    assert summary.count("finished") == 2 and summary.not_selected == 4
    trained = sorted((c[c.index("--agents") + 1], c[c.index("--seed") + 1])
                     for c in _launches(stub_env) if c[0] == "train")  # fmt: skip
    assert trained == [("1", "1"), ("3", "1")]
    left = [c for c in expand(grid) if c.key not in {("ppo", "iso", 1, 1), ("ppo", "iso", 3, 1)}]
    assert all(progress(c) == "new" and not c.run_dir.exists() for c in left)
    counts = json.loads((stub_env / "out" / "sweep.json").read_text())["counts"]
    assert (counts["cells"], counts["finished_now"], counts["not_selected"]) == (6, 2, 4)
    # uses of one key add: K=2 then K=1 is K in {1, 2}; the finished K = 1 cell is skipped
    again = run_sweep(grid, progress_bar=False, tools=TOOLS,
                      only=parse_only(["K=2", "K=1", "seed=1"], grid))  # fmt: skip
    assert (again.skipped, again.count("finished"), again.not_selected) == (1, 1, 4)


def test_only_on_the_command_line_and_in_the_dry_run(stub_env, capsys) -> None:
    path = _grid(stub_env, agents=[1, 2], seeds=[0])
    assert sweep_main([str(path), "--dry-run", "--only", "K=2"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "# ppo iso K=1 seed=0: not selected (--only)" in out
    assert "# ppo iso K=2 seed=0: new" in out
    assert sum(line.startswith("relay-train") for line in out) == 1
    assert out[-1].endswith("2 cells in " + str((stub_env / "out").resolve()) + ", 1 selected "
                            "by --only K=2 (dry run: nothing started)")  # fmt: skip
    assert _launches(stub_env) == []


@pytest.mark.parametrize(
    "only,message",
    [
        ("k=1", "unknown key 'k'; allowed: name, scenario, K, seed"),
        ("K=4", "K '4' is not in the grid"),
        ("scenario=iso,dir", "scenario 'dir' is not in the grid"),
        ("name=mappo", "allowed: ppo"),
        ("seed", "expected KEY=VALUE"),
    ],
)
def test_only_refuses_unknown_keys_and_values_in_one_line(stub_env, capsys, only, message):
    path = _grid(stub_env, agents=[1, 2], seeds=[0])
    with pytest.raises(SystemExit) as exc:
        sweep_main([str(path), "--dry-run", "--only", only])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    if only == "K=4":
        assert err.endswith("allowed: 1, 2")


# ---------------------------------------------------------------------- landed cells
def _git(*args: str, cwd: Path) -> None:
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=cwd,
                   check=True, capture_output=True)  # fmt: skip


def test_a_landed_cell_without_checkpoints_is_finished_and_skipped(stub_env) -> None:
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    grid = load_grid(_grid(stub_env, seeds=[0], steps=3))
    (cell,) = expand(grid)
    assert run_sweep(grid, progress_bar=False, tools=TOOLS).count("finished") == 1
    run = cell.run_dir
    # the rest of what relay-train leaves, and files being written when it was copied
    (run / "final_model.meta.json").write_text("{}")
    (run / "tb").mkdir()
    (run / "tb" / "events.out.tfevents.1").write_text("events")
    (run / "checkpoints" / "step_000000000004.partial.zip").write_text("")
    (cell.eval_dir / "results.csv.partial").write_text("")
    # the tree committed without checkpoints/ and *.partial files, then cloned elsewhere
    tree = stub_env / "out"
    (tree / ".gitignore").write_text("checkpoints/\n*.partial*\nrelay-sweep.lock\n")
    _git("init", "-q", cwd=tree)
    _git("add", ".", cwd=tree)
    _git("commit", "-qm", "landed", cwd=tree)
    clone = stub_env / "clone"
    _git("clone", "-q", str(tree), str(clone), cwd=stub_env)
    (landed,) = expand(grid, clone)
    assert not (landed.run_dir / "checkpoints").exists()
    assert sorted(p.name for p in landed.run_dir.parent.iterdir()) == ["0", "0.cell.json", "0.log"]
    assert not list(clone.rglob("*.partial*"))
    assert inspect(landed).state == "finished"
    before = len(_launches(stub_env))
    summary = run_sweep(grid, progress_bar=False, tools=TOOLS, out=clone)
    assert (summary.skipped, summary.results) == (1, [])
    assert len(_launches(stub_env)) == before  # nothing started


# ------------------------------------------------------------- an entry's own cells
def test_an_entry_may_have_its_own_scenarios_and_k(tmp_path) -> None:
    # ppo on the grid's 2 scenarios x 2 K; maddpg on iso only at K = 1, 3, 5 (its steps per K
    # need only its own K): 4 + 3 cells per seed, 2 seeds
    algos = ["ppo", {"algo": "maddpg", "scenarios": ["iso"], "agents": [1, 3, 5],
                     "steps": {1: 10, 3: 30, 5: 50}}]  # fmt: skip
    grid = load_grid(_grid(tmp_path, algorithms=algos, scenarios=["iso", "dir"], agents=[1, 2]))
    cells = expand(grid)
    assert grid.n_cells == len(cells) == 14
    maddpg = sorted({(c.scenario, c.agents, c.steps) for c in cells if c.name == "maddpg"})
    assert maddpg == [("iso", 1, 10), ("iso", 3, 30), ("iso", 5, 50)]
    assert {(c.scenario, c.agents) for c in cells if c.name == "ppo"} == {
        ("iso", 1), ("iso", 2), ("dir", 1), ("dir", 2)}  # fmt: skip
    # the report's cells from sweep.json's plan are the same cells
    plan = json.loads(json.dumps(grid_plan(grid)))
    assert sorted(c.key for c in plan_cells(tmp_path / "out", plan)) == sorted(
        c.key for c in cells)  # fmt: skip
    # --only K=5 selects maddpg's K = 5 (a K of an entry, not of the grid's list)
    assert parse_only(["K=5"], grid) is not None


def test_an_entrys_k_may_differ_by_scenario(tmp_path) -> None:
    # maddpg at K = 1, 3, 5 in iso and K = 1 in dir: 3 + 1 cells, each with its K's steps
    agents = {"iso": [1, 3, 5], "dir": [1]}
    algos = [{"algo": "maddpg", "scenarios": ["iso", "dir"], "agents": agents,
              "steps": {1: 10, 3: 30, 5: 50}}]  # fmt: skip
    grid = load_grid(_grid(tmp_path, algorithms=algos, agents=[2], seeds=[0]))
    cells = expand(grid)
    assert grid.n_cells == len(cells) == 4
    assert sorted((c.scenario, c.agents, c.steps) for c in cells) == [
        ("dir", 1, 10), ("iso", 1, 10), ("iso", 3, 30), ("iso", 5, 50)]  # fmt: skip
    plan = json.loads(json.dumps(grid_plan(grid)))
    assert sorted(c.key for c in plan_cells(tmp_path / "out", plan)) == sorted(
        c.key for c in cells)  # fmt: skip
    # K = 3 is a K of the entry (in iso), so --only K=3 is allowed; K = 2 (the grid's) is not
    assert parse_only(["K=3"], grid) is not None
    with pytest.raises(GridError, match="K=2"):
        parse_only(["K=2"], grid)


@pytest.mark.parametrize(
    "agents,message",
    [
        ({"iso": [1]}, "names each of the entry's scenarios \\(iso, dir\\) once; got iso"),
        ({"iso": [1], "dir": [1], "dir-jam": [1]}, "once; got iso, dir, dir-jam"),
        ({"iso": [1], "dir": []}, "algorithms\\[maddpg\\].agents.dir: is empty"),
    ],
)  # fmt: skip
def test_k_by_scenario_names_each_scenario_once(tmp_path, agents, message) -> None:
    entry = {"algo": "maddpg", "scenarios": ["iso", "dir"], "agents": agents}
    with pytest.raises(GridError, match=message):
        load_grid(_grid(tmp_path, algorithms=[entry]))


@pytest.mark.parametrize(
    "entry,message",
    [
        ({"algo": "ppo", "scenarios": ["iso", "moon"]},
         "algorithms[ppo].scenarios: got 'moon'; allowed: iso, iso-jam, dir, dir-jam"),
        ({"algo": "ppo", "scenarios": []}, "algorithms[ppo].scenarios: is empty"),
        ({"algo": "ppo", "agents": [1, 1]}, "algorithms[ppo].agents: got [1, 1]; an entry appears"),
        ({"algo": "ppo", "agents": [0]}, "algorithms[ppo].agents: got 0; every entry must be"),
    ],
)  # fmt: skip
def test_an_entrys_own_lists_are_checked(tmp_path, entry, message) -> None:
    with pytest.raises(GridError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_grid(_grid(tmp_path, algorithms=[entry]))


# ------------------------------------------------------------ settings that drifted
def test_a_cell_trained_with_other_settings_is_named_and_kept(stub_env, capsys) -> None:
    grid = load_grid(_grid(stub_env, seeds=[0], set={"ppo": ["n_games=32"]}))
    (cell,) = expand(grid)
    assert run_sweep(grid, progress_bar=False, tools=TOOLS).count("finished") == 1
    # what relay-train writes: the settings it trained with (here n_games 32, seed 0)
    trained = resolve_grid_settings(grid, framework_checks=False)[("ppo", "iso", 1)]
    assert (trained.n_games, trained.seed) == (32, 0)
    (cell.run_dir / "config.yaml").write_text(json.dumps({"settings": trained.to_dict()}))
    path = _grid(stub_env, seeds=[0], set={"ppo": ["n_games=32"]})
    assert sweep_main([str(path), "--dry-run"]) == 0
    assert "other settings" not in capsys.readouterr().out  # the same settings: nothing said
    # the grid now asks for 48 games (and 2 threads, which is not a different cell)
    path = _grid(stub_env, seeds=[0], set={"ppo": ["n_games=48", "threads=2"]})
    assert sweep_main([str(path), "--dry-run"]) == 0
    (line,) = [s for s in capsys.readouterr().out.splitlines() if s.startswith("# ppo")]
    assert line.startswith("# ppo iso K=1 seed=0: finished (trained with other settings than "
                           "the grid resolves now (n_games: 32 -> 48); kept as it is")  # fmt: skip
    before = len(_launches(stub_env))
    assert sweep_main([str(path), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "relay-sweep: warning: cell ppo/iso/1/0: trained with other settings" in err
    assert len(_launches(stub_env)) == before  # the finished cell is kept, nothing retrained
