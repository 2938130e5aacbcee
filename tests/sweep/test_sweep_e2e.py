"""relay-sweep and relay-eval --backend ray end to end, with real relay-train and relay-eval runs.

A tiny grid (PPO, iso, K = 1, seeds 0 and 1, a few hundred game steps, 20 evaluation states) is
swept on the local backend, reported, swept again (nothing may be retrained), and swept on Ray
(``ray.init(num_cpus=2)`` in this process) into a second tree, whose evaluation rows must be the
same bytes as the local ones. The Ray tests skip when Ray is not installed.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from relay_gym.evaluation import cli as eval_cli
from relay_gym.evaluation.results import read_results
from relay_gym.sweep.cell_state import progress, read_record
from relay_gym.sweep.cells import expand
from relay_gym.sweep.cli import main as sweep_main
from relay_gym.sweep.grid import load_grid
from relay_gym.sweep.run import run_sweep

pytest.importorskip("stable_baselines3")

#: Short PPO runs: 2 updates of 4 games x 64 steps, a checkpoint and a held-out evaluation each.
TINY_SET = ["n_games=4", "hyperparams.n_steps=64", "hyperparams.batch_size=64",
            "hyperparams.n_epochs=1", "eval.every=256", "eval.n_states=10",
            "checkpoint_every=256"]  # fmt: skip
N_STATES = 20


def _write_grid(path, out):
    path.write_text(json.dumps({
        "out": str(out), "algorithms": ["ppo"], "scenarios": ["iso"], "agents": [1],
        "seeds": [0, 1], "steps": 400, "set": {"ppo": TINY_SET},
        "eval": {"n_states": N_STATES},
    }))  # fmt: skip
    return path


@pytest.fixture(scope="module")
def local_tree(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep_local")
    grid = load_grid(_write_grid(root / "grid.yaml", root / "out"))
    summary = run_sweep(grid, backend="local", max_concurrent=2, progress_bar=False)
    return grid, summary


def test_local_sweep_trains_and_evaluates_every_cell(local_tree):
    grid, summary = local_tree
    assert summary.count("finished") == 2 and summary.trained == 2, summary.results
    for cell in expand(grid):
        assert progress(cell) == "finished"
        table = read_results(cell.eval_dir / "results.csv")
        labels = sorted(set(table["policy"]))
        assert labels == sorted(["baseline", cell.rel])
        assert (table["policy"] == cell.rel).sum() == N_STATES
        assert [launch["phase"] for launch in read_record(cell)["launches"]] == ["train", "eval"]


def test_report_matches_the_evaluation_rows(local_tree, tmp_path):
    grid, _ = local_tree
    assert sweep_main(["report", str(grid.out), "--report-dir", str(tmp_path), "--bootstrap",
                       "200"]) == 0  # fmt: skip
    with open(tmp_path / "report.csv") as fh:
        (row,) = list(csv.DictReader(fh))
    assert (row["algorithm"], row["scenario"], row["K"]) == ("ppo", "iso", "1")
    assert (row["n_seeds"], row["n_states"]) == ("2", str(N_STATES))
    # the same figures computed here from the two cells' results files
    V, ok, base = [], [], None
    for cell in expand(grid):
        t = read_results(cell.eval_dir / "results.csv")
        mine, b = t["policy"] == cell.rel, t["policy"] == "baseline"
        V.append(t["V"][mine][np.argsort(t["idx"][mine])])
        ok.append(t["success"][mine][np.argsort(t["idx"][mine])])
        base = t["V"][b][np.argsort(t["idx"][b])]
    assert float(row["V_mean"]) == pytest.approx(np.mean(V))
    assert float(row["success"]) == pytest.approx(np.mean(ok))
    assert float(row["V_base"]) == pytest.approx(base.mean())
    assert float(row["V_ratio"]) == pytest.approx(np.mean(V) / base.mean())
    wins = np.mean([(v > base) + 0.5 * (v == base) for v in V])
    assert float(row["prob_improvement"]) == pytest.approx(wins)
    for key in ("V_mean", "success", "V_ratio"):
        assert float(row[f"{key}_lo"]) <= float(row[key]) <= float(row[f"{key}_hi"])
    # the recipe: the warm start of the runs' resolved settings, as config.yaml records it
    import yaml

    ws = yaml.safe_load((expand(grid)[0].run_dir / "config.yaml").read_text())["settings"]
    expert = (ws.get("warm_start") or {}).get("expert")
    assert row["recipe"] == (f"warm start from {expert}" if expert else "from scratch")
    name = f"ppo (warm start from {expert})" if expert else "ppo"
    md = (tmp_path / "report.md").read_text()
    assert md.startswith("**Complete report**: all 2 cells of the grid finished.")
    assert f"| {name} | iso | 1 | 1 | no | 2 | 20 |" in md  # K, trained K, zero-shot, seeds, states
    assert (tmp_path / "v_ratio_vs_K.png").stat().st_size > 0
    assert (tmp_path / "learning_curves.png").stat().st_size > 0


def test_second_sweep_on_a_finished_grid_retrains_nothing(local_tree):
    grid, _ = local_tree
    cells = expand(grid)
    before = {c.rel: (c.run_dir / "final_model.zip").stat().st_mtime_ns for c in cells}
    launches = {c.rel: len(read_record(c)["launches"]) for c in cells}
    again = run_sweep(grid, backend="local", progress_bar=False)
    assert again.skipped == 2 and again.results == [] and again.trained == 0
    assert {c.rel: (c.run_dir / "final_model.zip").stat().st_mtime_ns for c in cells} == before
    assert {c.rel: len(read_record(c)["launches"]) for c in cells} == launches


def test_a_moved_tree_resumes_its_evaluations(local_tree, tmp_path):
    # the tree copied to another path: a cell whose evaluation was cut off is evaluated by
    # relay-eval in place (the same model: same sha256, same path inside the run), the other
    # is reused as it is, and the report reads the moved tree
    grid, _ = local_tree
    moved = tmp_path / "moved" / "out"
    shutil.copytree(grid.out, moved)
    c0, c1 = expand(grid, moved)
    results = c1.eval_dir / "results.csv"
    whole = results.read_bytes()
    results.write_bytes(whole[: whole.rindex(b"\n", 0, len(whole) - 1) + 1])  # one row gone
    (c1.eval_dir / "summary.csv").unlink()
    assert (progress(c0), progress(c1)) == ("finished", "evaluate")
    again = run_sweep(grid, backend="local", progress_bar=False, out=moved, check_settings=False)
    assert again.skipped == 1 and again.count("finished") == 1, again.results
    assert again.trained == 0 and again.results[0]["evaluated"]
    assert results.read_bytes() == whole
    run = json.loads((c1.eval_dir / "run.json").read_text())
    assert run["policies"][c1.rel]["path"] == str(c1.run_dir / "final_model.zip")
    assert sweep_main(["report", str(moved), "--bootstrap", "50", "--no-figures"]) == 0


def test_backend_ray_without_ray_is_one_clear_error(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(SystemExit) as info:
        eval_cli.main(["--backend", "ray", "--n-states", "5", "--out", str(tmp_path / "e")])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "pip install 'relay-gym[ray]'" in err and "Traceback" not in err
    grid = _write_grid(tmp_path / "g.yaml", tmp_path / "o")
    with pytest.raises(SystemExit) as info:
        sweep_main([str(grid), "--backend", "ray"])
    assert info.value.code == 2 and "pip install 'relay-gym[ray]'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------- Ray
@pytest.fixture(scope="module")
def ray_instance():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_relay_eval_rows_are_the_same_on_ray_and_locally(ray_instance, tmp_path):
    # 2 chunks of 500 states per policy, so the Ray run has 4 tasks on 2 CPUs; random is seeded
    # per chunk, so a chunk played elsewhere or in another order would show in its rows
    args = ["--policy", "passive", "random", "--no-baseline", "--scenario", "iso", "--agents",
            "2", "--n-states", "1000", "--no-progress"]  # fmt: skip
    assert eval_cli.main([*args, "--out", str(tmp_path / "local"), "--workers", "1"]) == 0
    assert eval_cli.main([*args, "--out", str(tmp_path / "ray"), "--backend", "ray"]) == 0
    local = (tmp_path / "local" / "results.csv").read_bytes()
    assert local.count(b"\n") == 1 + 2000
    assert (tmp_path / "ray" / "results.csv").read_bytes() == local
    assert ray_instance.is_initialized()  # an instance started by the caller is left running


def test_ray_sweep_gives_the_local_sweeps_evaluation_rows(ray_instance, local_tree, tmp_path):
    grid_local, _ = local_tree
    grid = load_grid(_write_grid(tmp_path / "grid.yaml", tmp_path / "out"))
    # cell 0 is copied from the local tree without its evaluation (Ray only evaluates it);
    # cell 1 is trained and evaluated from scratch in a Ray task
    src0, dst0 = expand(grid_local)[0], expand(grid)[0]
    shutil.copytree(src0.run_dir, dst0.run_dir, ignore=shutil.ignore_patterns("eval"))
    assert progress(dst0) == "evaluate"
    summary = run_sweep(grid, backend="ray", progress_bar=False)
    states = sorted((r["key"][3], r["state"], r["trained"]) for r in summary.results)
    assert states == [(0, "finished", False), (1, "finished", True)]
    for here, there in zip(expand(grid_local), expand(grid), strict=True):
        rows = (there.eval_dir / "results.csv").read_bytes()
        assert rows == (here.eval_dir / "results.csv").read_bytes(), there.rel


_RAY_KILL_SCRIPT = """
import sys
from relay_gym.sweep.grid import load_grid
from relay_gym.sweep.run import SweepInterrupted, run_sweep
stub = sys.argv[2]
tools = {"relay-train": [sys.executable, stub, "train"],
         "relay-eval": [sys.executable, stub, "eval"]}
try:
    run_sweep(load_grid(sys.argv[1]), backend="ray", progress_bar=False, tools=tools)
except SweepInterrupted as exc:
    sys.exit(128 + exc.signum)
"""


def _processes_mentioning(text: str) -> list[str]:
    found = []
    for proc in Path("/proc").iterdir():
        try:
            cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if text in cmd and str(os.getpid()) != proc.name:
            found.append(f"{proc.name}: {cmd[:100]}")
    return found


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to look for processes")
def test_sigterm_ends_a_ray_sweep_and_its_ray_instance(tmp_path):
    pytest.importorskip("ray")
    from tests.sweep.test_sweep import STUB, _grid

    path = _grid(tmp_path, steps=100_000)  # stand-in runs that never finish by themselves
    cells = expand(load_grid(path))
    ray_tmp = tempfile.mkdtemp(prefix="rsw", dir="/tmp")  # short: Ray's socket paths
    env = {**os.environ, "STUB_STEP_S": "0.01", "RAY_TMPDIR": ray_tmp}
    proc = subprocess.Popen([sys.executable, "-c", _RAY_KILL_SCRIPT, str(path), str(STUB)],
                            env=env)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not all(progress(c) == "resume" for c in cells):
            assert time.monotonic() < deadline and proc.poll() is None, "tasks did not start"
            time.sleep(0.1)
        assert _processes_mentioning(ray_tmp), "the Ray instance is not under RAY_TMPDIR"
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=120) == 128 + signal.SIGTERM
    finally:
        if proc.poll() is None:
            proc.kill()
    for cell in cells:
        assert read_record(cell)["state"] == "interrupted"
        assert json.loads((cell.run_dir / "status.json").read_text())["state"] == "interrupted"
    assert not list(Path(cells[0].out).glob(".relay-sweep-stop-*"))
    deadline = time.monotonic() + 20
    while (left := _processes_mentioning(ray_tmp) + _processes_mentioning(str(STUB))) and (
        time.monotonic() < deadline
    ):
        time.sleep(0.5)
    assert left == []
    shutil.rmtree(ray_tmp, ignore_errors=True)


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc to look for processes")
def test_sigkill_of_a_ray_driver_leaves_no_ray_process_and_checkpoints(tmp_path):
    pytest.importorskip("ray")
    from relay_gym.sweep.ray_guard import GRACE_S, KILL_AFTER_S, descendants
    from tests.sweep.test_sweep import STUB, _grid

    path = _grid(tmp_path, steps=100_000)  # stand-in runs that never finish by themselves
    cells = expand(load_grid(path))
    ray_tmp = tempfile.mkdtemp(prefix="rsw", dir="/tmp")
    env = {**os.environ, "STUB_STEP_S": "0.01", "RAY_TMPDIR": ray_tmp}
    proc = subprocess.Popen([sys.executable, "-c", _RAY_KILL_SCRIPT, str(path), str(STUB)],
                            env=env, start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not all(progress(c) == "resume" for c in cells):
            assert time.monotonic() < deadline and proc.poll() is None, "tasks did not start"
            time.sleep(0.1)
        started = descendants(proc.pid)  # Ray's processes, its workers and the commands
        assert len(started) > 4
        proc.kill()  # no handler runs, ray.shutdown neither
        proc.wait(timeout=30)
        deadline = time.monotonic() + GRACE_S + KILL_AFTER_S + 30
        while (left := [p for p, t in started.items() if (st := _stat(p)) and st == t]) and (
            time.monotonic() < deadline
        ):
            time.sleep(0.5)
        assert left == [], [_cmdline(p) for p in left]
    finally:
        if proc.poll() is None:
            proc.kill()
    for cell in cells:  # the commands got SIGTERM (not SIGKILL) and checkpointed
        assert json.loads((cell.run_dir / "status.json").read_text())["state"] == "interrupted"
        (launch,) = read_record(cell)["launches"]
        assert launch["rc"] is None  # the launch in flight is on record
    shutil.rmtree(ray_tmp, ignore_errors=True)


def _stat(pid: int) -> str | None:
    from relay_gym.sweep.ray_guard import _stat as stat

    found = stat(pid)
    return None if found is None else found[1]


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()[:80]
    except OSError:
        return f"{pid} (gone)"


@pytest.mark.parametrize(
    ("policy", "message"),
    [
        ("raises_later", "while playing states 0..4 failed: RuntimeError: the network exploded"),
        ("dies_in_a_worker", "a Ray task playing states 0..4 failed"),
    ],
)
def test_relay_eval_on_ray_reports_a_failing_chunk_in_one_line(
    ray_instance, tmp_path, capsys, policy, message
):
    args = ["--policy", f"tests.reliability_policies:{policy}", "--no-baseline", "--scenario",
            "iso", "--agents", "1", "--n-states", "5", "--no-progress", "--backend", "ray",
            "--out", str(tmp_path / "e")]  # fmt: skip
    with pytest.raises(SystemExit) as info:
        eval_cli.main(args)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err
