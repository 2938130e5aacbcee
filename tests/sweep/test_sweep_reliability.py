"""relay-sweep as a hostile but ordinary user tries it: damaged trees, odd grid files, full
disks, signals, moved trees (issue 31's fourteen cases, with the stand-in programs of
tests/sweep_stub.py so that each test takes seconds).

What is expected comes from the sweep's contract: a cell is finished only when its files say so
(the final model, exactly the grid's states, a summary that agrees), the report is a report of
the grid and says when it is partial, a bad grid is refused in one line (exit status 2) before
anything runs, the sweep's records are written atomically and a record that cannot be written
stops the sweep in one line, and the counts of the summary line are true.
"""

from __future__ import annotations

import errno
import hashlib
import itertools
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import types
from pathlib import Path

import pytest

from relay_gym.evaluation.results import open_run_folder
from relay_gym.sweep import records
from relay_gym.sweep.cell_state import inspect, progress, read_record
from relay_gym.sweep.cells import expand, iter_cells
from relay_gym.sweep.cli import main as sweep_main
from relay_gym.sweep.grid import GridError, load_grid
from relay_gym.sweep.run import TreeLock, plan_lines, run_sweep
from tests.sweep.test_sweep import STUB, TOOLS, _grid, _launches

ROOT = Path(__file__).resolve().parents[2]
N_STATES = 20  # the states of _grid's evaluation


def _sweep(path: Path, **kw) -> object:
    return run_sweep(load_grid(path), progress_bar=False, tools=TOOLS, check_settings=False, **kw)


def _cli(argv: list[str], monkeypatch) -> int:
    """relay-sweep's command line with the stand-in programs."""
    monkeypatch.setattr("relay_gym.sweep.run.default_tools", lambda: TOOLS)
    return sweep_main([str(a) for a in argv])


def _report(out: Path, dest: Path, *extra: str) -> int:
    return sweep_main(["report", str(out), "--report-dir", str(dest), "--bootstrap", "50",
                       "--no-figures", *extra])  # fmt: skip


def _rows(text: str) -> dict[tuple[str, ...], list[float]]:
    """A results.csv's rows by (idx, K, scenario, policy): their numbers (compared with a
    tolerance, never byte for byte)."""
    out = {}
    for line in text.splitlines()[1:]:
        cells = line.split(",")
        out[tuple(cells[:4])] = [float(x) for x in cells[4:]]
    return out


def _cells_csv(dest: Path) -> dict[tuple[str, str], dict]:
    import csv

    with open(dest / "cells.csv") as fh:
        return {(r["K"], r["seed"]): r for r in csv.DictReader(fh)}


# ------------------------------------------------------------------ 1. a missing final model
def test_a_missing_final_model_is_never_replaced_by_a_stand_in(stub_env, monkeypatch, capsys):
    path = _grid(stub_env, seeds=[0])
    assert _sweep(path).count("finished") == 1
    (cell,) = expand(load_grid(path))
    (cell.run_dir / "final_model.zip").unlink()
    (cell.run_dir / "best_model.zip").write_text("the best model so far")  # a stand-in
    for p in sorted(cell.eval_dir.rglob("*"), reverse=True):
        p.unlink()
    cell.eval_dir.rmdir()
    n_before = len(_launches(stub_env))
    capsys.readouterr()
    assert _cli([path, "--no-progress"], monkeypatch) == 1
    err = capsys.readouterr().err
    assert f"{cell.run_dir / 'final_model.*'} is missing" in err
    assert len(_launches(stub_env)) == n_before  # nothing evaluated (no stand-in), nothing run
    assert not cell.eval_dir.exists()
    assert read_record(cell)["state"] == "failed"


def test_an_evaluation_of_a_stand_in_model_is_set_aside_and_redone(stub_env):
    path = _grid(stub_env, seeds=[0])
    assert _sweep(path).count("finished") == 1
    (cell,) = expand(load_grid(path))
    run_json = cell.eval_dir / "run.json"
    run = json.loads(run_json.read_text())
    run["policies"][cell.rel]["path"] = str(cell.run_dir / "best_model.zip")  # a stand-in
    run_json.write_text(json.dumps(run))
    found = inspect(cell)
    assert found.state == "reevaluate"
    assert found.reason == f"{cell.eval_dir} played best_model.zip, not the final model " \
        "final_model.zip"  # fmt: skip
    assert _sweep(path).count("finished") == 1
    assert (cell.run_dir.parent / "0.eval-aside-1" / "run.json").exists()
    played = json.loads(run_json.read_text())["policies"][cell.rel]["path"]
    assert played == str(cell.run_dir / "final_model.zip")


# ------------------------------------------------------------------ 2. truncated results
@pytest.mark.parametrize("cut", ["rows", "mid-line"])
def test_truncated_results_are_seen_reported_and_repaired(stub_env, capsys, cut):
    path = _grid(stub_env, seeds=[0, 1, 2])
    assert _sweep(path).count("finished") == 3
    c0, c1, c2 = expand(load_grid(path))
    results = c1.eval_dir / "results.csv"
    whole = results.read_text()
    lines = whole.splitlines(keepends=True)
    # 1 header + 20 baseline rows + 20 rows of the model; summary.csv is kept
    assert len(lines) == 1 + 2 * N_STATES
    if cut == "rows":
        results.write_text("".join(lines[:-5]))  # the model's last 5 states gone
        want = f"holds {2 * N_STATES - 5} of the {2 * N_STATES} rows"
    else:
        results.write_text(whole[: len(whole) - len(lines[-1]) // 2])  # the last line cut
        want = "(its last line cut off)"
    assert progress(c1) == "evaluate" and want in inspect(c1).reason
    # the report leaves the seed out and says so in its first line and its exit status
    dest = stub_env / "report"
    assert _report(c0.run_dir.parents[3], dest) == 1
    first = (dest / "report.md").read_text().splitlines()[0]
    assert first.startswith("**Partial report**: 2 of 3 cells of the grid finished")
    assert "1 unfinished" in first
    row = _cells_csv(dest)[("1", "1")]
    assert row["state"] == "unfinished" and want in row["reason"]
    # the next sweep evaluates that cell again, and only it
    n_before = len(_launches(stub_env))
    summary = _sweep(path)
    assert summary.skipped == 2 and summary.count("finished") == 1 and summary.trained == 0
    new = _launches(stub_env)[n_before:]
    assert [c[0] for c in new] == ["eval"] and new[0][new[0].index("--policy") + 1] == c1.rel
    repaired, complete = _rows(results.read_text()), _rows(whole)
    assert repaired.keys() == complete.keys() and progress(c1) == "finished"
    assert all(repaired[k] == pytest.approx(complete[k]) for k in complete)
    assert _report(c0.run_dir.parents[3], dest) == 0


def test_an_evaluation_of_other_states_is_set_aside_and_redone(stub_env):
    path = _grid(stub_env, seeds=[0])
    assert _sweep(path).count("finished") == 1
    (cell,) = expand(load_grid(path))
    results = cell.eval_dir / "results.csv"
    results.write_text(results.read_text() + f"99,1,iso,{cell.rel},1.5,1,10,1.0,0.3,4.0\n")
    assert progress(cell) == "reevaluate"
    assert _sweep(path).count("finished") == 1
    assert (cell.run_dir.parent / "0.eval-aside-1" / "results.csv").exists()
    assert progress(cell) == "finished"


# ------------------------------------------------------------------ 3. the report of the grid
def test_report_lists_failed_and_never_started_cells(stub_env, monkeypatch, capsys):
    assert _sweep(_grid(stub_env, seeds=[0, 1])).count("finished") == 2
    flag = stub_env / "fail"
    flag.write_text("always")
    monkeypatch.setenv("STUB_FAIL", str(flag))
    summary = _sweep(_grid(stub_env, seeds=[0, 1, 2]))
    assert summary.count("failed") == 1 and summary.skipped == 2
    four = _grid(stub_env, seeds=[0, 1, 2, 3])  # the grid now has a seed never started
    dest = stub_env / "report"
    capsys.readouterr()
    assert _report(stub_env / "out", dest, "--grid", str(four)) == 1
    assert "Partial report: 2 of 4 cells" in capsys.readouterr().err
    md = (dest / "report.md").read_text()
    assert md.splitlines()[0] == (
        "**Partial report**: 2 of 4 cells of the grid finished (1 failed, 0 running, "
        "0 interrupted, 0 unfinished, 1 missing). The rows below use the finished cells only."
    )
    assert "| ppo | iso | 1 | 2 | failed | train, exit status 3: stub relay-train: failing" in md
    assert "| ppo | iso | 1 | 3 | missing | never started |" in md
    assert "| ppo | iso | 1 | 1 | no | 2 | 20 |" in md  # the table: the two finished seeds


def test_report_while_a_sweep_holds_the_tree_is_partial(stub_env):
    path = _grid(stub_env, seeds=[0, 1])
    assert _sweep(path).count("finished") == 2
    dest = stub_env / "report"
    with TreeLock(stub_env / "out"):
        assert _report(stub_env / "out", dest) == 1
    first = (dest / "report.md").read_text().splitlines()[0]
    assert first.startswith("**Partial report**: 2 of 2 cells") and "another relay-sweep" in first
    assert _report(stub_env / "out", dest) == 0
    assert (dest / "report.md").read_text().startswith("**Complete report**: all 2 cells")


def test_report_without_a_grid_is_refused_in_one_line(tmp_path, capsys):
    (tmp_path / "ppo").mkdir()
    with pytest.raises(SystemExit) as info:
        _report(tmp_path, tmp_path / "r")
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "has no sweep.json" in err and "--grid" in err and "Traceback" not in err


# ------------------------------------------------------------------ 4. garbage in status.json
def test_garbage_status_fails_the_cell_in_one_line_and_leaves_the_report(stub_env, monkeypatch,
                                                                         capsys):  # fmt: skip
    path = _grid(stub_env, seeds=[0, 1])
    assert _sweep(path).count("finished") == 2
    c0, c1 = expand(load_grid(path))
    (c1.run_dir / "status.json").write_text("{'state': finished")
    n_before = len(_launches(stub_env))
    capsys.readouterr()
    assert _cli([path, "--no-progress"], monkeypatch) == 1
    err = capsys.readouterr().err
    assert f"{c1.run_dir / 'status.json'} is not relay-train's status (not JSON)" in err
    assert len(_launches(stub_env)) == n_before  # no relay-train "nothing to do" loop
    assert len(read_record(c1)["errors"]) == 1  # not retried: the same file, the same answer
    dest = stub_env / "report"
    assert _report(stub_env / "out", dest) == 1
    assert "| ppo | iso | 1 | 1 | no | 1 | 20 |" in (dest / "report.md").read_text()
    assert _cells_csv(dest)[("1", "1")]["state"] == "failed"


# ------------------------------------------------------------------ 5-7, 14. grid files
@pytest.mark.parametrize(
    ("name", "message"),
    [("..", "a folder name of letters"), ("report", "is reserved"), ("a/b", "a folder name"),
     ("sweep.json", "is reserved"), (".hidden", "a folder name")],
)  # fmt: skip
def test_names_that_escape_or_shadow_the_tree_are_refused(tmp_path, name, message):
    with pytest.raises(GridError) as info:
        load_grid(_grid(tmp_path, algorithms=[{"name": name, "algo": "ppo"}]))
    assert message in str(info.value) and repr(name) in str(info.value)


def test_a_key_written_twice_is_refused(tmp_path, capsys):
    path = tmp_path / "g.yaml"
    path.write_text("algorithms: [ppo]\nscenarios: [iso]\nagents: [1]\nseeds: [0]\n"
                    "steps: 3\nseeds: [5]\n")  # fmt: skip
    with pytest.raises(SystemExit) as info:
        sweep_main([str(path), "--dry-run"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "line 6: key 'seeds' appears twice in one mapping" in err and err.count("\n") == 1
    nested = tmp_path / "n.yaml"
    nested.write_text("algorithms: [{algo: ppo, steps: 3, steps: 4}]\nscenarios: [iso]\n"
                      "agents: [1]\nseeds: [0]\nsteps: 3\n")  # fmt: skip
    with pytest.raises(GridError, match="key 'steps' appears twice"):
        load_grid(nested)


def test_a_grid_file_that_is_not_utf8_is_refused_in_one_line(tmp_path, capsys):
    path = tmp_path / "g.yaml"
    path.write_bytes(b"algorithms: [ppo]\n# caf\xe9\nscenarios: [iso]\n")
    with pytest.raises(SystemExit) as info:
        sweep_main([str(path)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "not UTF-8 text (byte 0xe9 at offset 23)" in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"seeds": 3}, "seeds: got 3; a list of seeds: [3] for that seed alone, [0, 1, 2]"),
        ({"eval": []}, "eval: got []; a mapping"),
        ({"eval": {}}, "eval: got {}; a mapping"),
        ({"eval": None}, "eval: got None; a mapping"),
    ],
)
def test_ambiguous_seeds_and_empty_eval_are_refused(tmp_path, change, message):
    with pytest.raises(GridError) as info:
        load_grid(_grid(tmp_path, **change))
    assert message in str(info.value)


def test_unknown_set_keys_are_refused_at_the_grid_check(stub_env, monkeypatch, capsys):
    pytest.importorskip("stable_baselines3")
    for bad, message in (
        ("hyperparams.n_stepz=4", "hyperparams.n_stepz: not an argument of SB3's PPO"),
        ("evall.every=4", "unknown keys ['evall']"),
    ):
        path = _grid(stub_env, set={"ppo": [bad]})
        for extra in ([], ["--dry-run"]):
            with pytest.raises(SystemExit) as info:
                _cli([path, "--no-progress", *extra], monkeypatch)
            assert info.value.code == 2
            err = capsys.readouterr().err
            assert "algorithms[ppo] at iso K=1: relay-train would refuse the cell" in err
            assert message in err and err.count("\n") == 1
    assert _launches(stub_env) == [] and not (stub_env / "out").exists()


def test_an_out_that_is_a_file_is_refused_in_one_line(stub_env, monkeypatch, capsys):
    path = _grid(stub_env)
    (stub_env / "out").write_text("a file")
    with pytest.raises(SystemExit) as info:
        _cli([path, "--no-progress"], monkeypatch)
    assert info.value.code == 2
    assert "is a file, not a folder" in capsys.readouterr().err and _launches(stub_env) == []


@pytest.mark.parametrize("option", ["--max-concurrent", "--cpus-per-run"])
def test_dry_run_refuses_a_concurrency_below_one(tmp_path, capsys, option):
    with pytest.raises(SystemExit) as info:
        sweep_main([str(_grid(tmp_path)), "--dry-run", option, "0"])
    assert info.value.code == 2
    assert f"{option}: got 0; must be >= 1" in capsys.readouterr().err


# ------------------------------------------------------------------ 8. a full disk
def _full_disk_after(monkeypatch, n_writes: int) -> list[Path]:
    """Records fail with ENOSPC after ``n_writes`` good ones (their temporary file already
    created, as on a full disk); returns the records attempted."""
    real = records.os.fsync
    tried: list[Path] = []

    def fsync(fd: int) -> None:
        tried.append(Path(os.readlink(f"/proc/self/fd/{fd}")))
        if len(tried) > n_writes:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd)

    monkeypatch.setattr(records.os, "fsync", fsync)
    return tried


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc/self/fd")
@pytest.mark.parametrize("n_writes", [0, 2])
def test_a_full_disk_stops_the_sweep_in_one_line_with_nothing_half_written(
    stub_env, monkeypatch, capsys, n_writes
):
    path = _grid(stub_env, seeds=[0, 1])
    tried = _full_disk_after(monkeypatch, n_writes)
    capsys.readouterr()
    assert _cli([path, "--no-progress", "--max-concurrent", "1"], monkeypatch) == 1
    err = capsys.readouterr().err
    assert "relay-sweep: error: cannot write the record" in err
    assert "[Errno 28] No space left on device" in err and "Traceback" not in err
    assert len(tried) > n_writes  # it got to the full disk
    out = stub_env / "out"
    assert not list(out.rglob("*.tmp"))
    for record in out.rglob("*.json"):  # each record whole: the old one or the new one
        json.loads(record.read_text())
    launched = _launches(stub_env)
    if n_writes == 0:  # not even sweep.json: nothing started
        assert launched == [] and not (out / "sweep.json").exists()
    else:  # sweep.json and the first cell's "running" record: its launch not recorded, not run
        assert launched == []
        assert read_record(expand(load_grid(path))[0])["launches"] == []
    monkeypatch.undo()  # space again: the rerun finishes, nothing moved aside
    monkeypatch.setenv("STUB_LOG", str(stub_env / "stub.log"))
    assert _sweep(path).count("finished") == 2
    assert not [p for p in out.rglob("*") if "abandoned" in p.name or p.suffix == ".tmp"]


# ------------------------------------------------------------------ 9. a moved tree
def test_a_moved_evaluation_folder_keeps_its_model(tmp_path):
    """relay-eval identifies a model by its content and its path relative to the run folder."""
    model = tmp_path / "a" / "run" / "final_model.zip"
    model.parent.mkdir(parents=True)
    model.write_bytes(b"weights")
    sha = hashlib.sha256(b"weights").hexdigest()

    def spec(path: Path, digest: str = sha) -> dict:
        return {"kind": "sb3 model", "path": str(path), "sha256": digest, "meta_sha256": None}

    identity, request = {"states": {"seed": 1}}, {"argv": []}
    open_run_folder(model.parent / "eval", identity, request, {"run": spec(model)}).close()
    moved = tmp_path / "b" / "c" / "run"
    moved.parent.mkdir(parents=True)
    (tmp_path / "a" / "run").rename(moved)
    new = moved / "final_model.zip"
    open_run_folder(moved / "eval", identity, request, {"run": spec(new)}).close()
    run = json.loads((moved / "eval" / "run.json").read_text())
    assert run["policies"]["run"]["path"] == str(new)  # the record follows the tree
    with pytest.raises(ValueError, match="stood for"):  # other bytes: another model
        open_run_folder(moved / "eval", identity, request, {"run": spec(new, "0" * 64)})
    elsewhere = tmp_path / "other.zip"
    elsewhere.write_bytes(b"weights")
    with pytest.raises(ValueError, match="stood for"):  # the same bytes at another place
        open_run_folder(moved / "eval", identity, request, {"run": spec(elsewhere)})


def test_a_moved_tree_resumes_and_reports(stub_env):
    path = _grid(stub_env, seeds=[0, 1])
    assert _sweep(path).count("finished") == 2
    moved = stub_env / "elsewhere" / "tree"
    moved.parent.mkdir()
    (stub_env / "out").rename(moved)
    c0, c1 = expand(load_grid(path), moved)
    (c1.eval_dir / "summary.csv").unlink()
    assert (progress(c0), progress(c1)) == ("finished", "evaluate")
    summary = _sweep(path, out=moved)
    assert summary.skipped == 1 and summary.count("finished") == 1 and summary.trained == 0
    assert _report(moved, stub_env / "report") == 0


# ------------------------------------------------------------------ 10. counts that are true
def test_counts_separate_finished_trained_retried_and_failed(stub_env, monkeypatch, capsys):
    flag = stub_env / "fail"
    flag.write_text("once")
    monkeypatch.setenv("STUB_FAIL", str(flag))
    path = _grid(stub_env, seeds=[0, 1])
    capsys.readouterr()
    assert _cli([path, "--no-progress", "--max-concurrent", "1"], monkeypatch) == 0
    out = capsys.readouterr().out
    assert ("relay-sweep: 2 cells: 0 already finished, 2 finished now (2 trained, 1 retried), "
            "0 failed, 0 interrupted") in out  # fmt: skip
    counts = json.loads((stub_env / "out" / "sweep.json").read_text())["counts"]
    assert counts == {"cells": 2, "already_finished": 0, "finished_now": 2, "trained": 2,
                      "retried": 1, "failed": 0, "interrupted": 0,
                      "not_selected": 0}  # fmt: skip
    flag.write_text("kill once")  # relay-train killed by SIGKILL, then retried
    path3 = _grid(stub_env, seeds=[0, 1, 2])
    assert _cli([path3, "--no-progress"], monkeypatch) == 0
    assert ("3 cells: 2 already finished, 1 finished now (1 trained, 1 retried), 0 failed"
            in capsys.readouterr().out)  # fmt: skip
    (record,) = [read_record(c) for c in expand(load_grid(path3)) if c.seed == 2]
    assert [launch["rc"] for launch in record["launches"]] == [-signal.SIGKILL, 0, 0]
    flag.write_text("always")
    path3 = _grid(stub_env, seeds=[0, 1, 2, 3])
    assert _cli([path3, "--no-progress"], monkeypatch) == 1
    out = capsys.readouterr().out
    assert ("4 cells: 3 already finished, 0 finished now (0 trained, 1 retried), 1 failed"
            in out)  # fmt: skip


# ------------------------------------------------------------------ 11. SIGKILL and SIGHUP
_CLI_SCRIPT = textwrap.dedent(
    """
    import sys
    import relay_gym.sweep.run as run
    stub = sys.argv[2]
    run.default_tools = lambda: {"relay-train": [sys.executable, stub, "train"],
                                 "relay-eval": [sys.executable, stub, "eval"]}
    from relay_gym.sweep.cli import main
    sys.exit(main([sys.argv[1], "--no-progress", "--max-concurrent", "1"]))
    """
)


def _start(path: Path) -> subprocess.Popen:
    env = {**os.environ, "STUB_STEP_S": "0.01", "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-c", _CLI_SCRIPT, str(path), str(STUB)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # fmt: skip


def _wait_for(predicate, proc: subprocess.Popen, what: str) -> None:  # noqa: ANN001
    deadline = time.monotonic() + 120
    while not predicate():
        assert time.monotonic() < deadline and proc.poll() is None, f"no {what}"
        time.sleep(0.05)


def test_sighup_stops_the_sweep_like_sigterm(stub_env):
    path = _grid(stub_env, steps=100_000, seeds=[0])  # a stand-in run that never ends by itself
    (cell,) = expand(load_grid(path))
    proc = _start(path)
    try:
        _wait_for(lambda: progress(cell) == "resume", proc, "training")
        proc.send_signal(signal.SIGHUP)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 128 + signal.SIGHUP
    assert "relay-sweep: interrupted" in err and "Traceback" not in err
    assert json.loads((stub_env / "out" / "sweep.json").read_text())["state"] == "interrupted"
    assert read_record(cell)["state"] == "interrupted"
    assert json.loads((cell.run_dir / "status.json").read_text())["state"] == "interrupted"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_sigkill_of_the_sweep_keeps_the_launch_in_flight(stub_env):
    path = _grid(stub_env, steps=100_000, seeds=[0])
    (cell,) = expand(load_grid(path))
    proc = _start(path)
    try:
        _wait_for(lambda: progress(cell) == "resume", proc, "training")
        proc.kill()
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    (launch,) = read_record(cell)["launches"]
    assert launch["phase"] == "train" and launch["rc"] is None and "started" in launch
    status = cell.run_dir / "status.json"  # the stand-in got SIGTERM from the kernel
    deadline = time.monotonic() + 30
    while not status.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert progress(cell) == "resume"
    # the next sweep marks that launch lost and continues the run (the stand-in resumes past
    # a shorter --steps at once)
    assert _sweep(_grid(stub_env, steps=3, seeds=[0])).count("finished") == 1
    lost, resumed, evaluated = read_record(cell)["launches"]
    assert lost["lost"] is True and lost["rc"] is None
    assert "--resume" in resumed["command"] and resumed["rc"] == 0
    assert evaluated["phase"] == "eval" and "lost" not in resumed


def test_a_grid_with_more_steps_continues_its_finished_runs(stub_env, monkeypatch, capsys):
    assert _sweep(_grid(stub_env, seeds=[0])).count("finished") == 1
    longer = _grid(stub_env, seeds=[0], steps=5)
    (cell,) = expand(load_grid(longer))
    found = inspect(cell)
    assert (found.state, found.reason) == (
        "resume",
        "trained for 3 game steps, the grid asks 5: relay-train --resume continues it",
    )
    n_before = len(_launches(stub_env))
    assert _sweep(longer).count("finished") == 1
    train, evaluate = _launches(stub_env)[n_before:]
    assert "--resume" in train and train[train.index("--steps") + 1] == "5"
    assert evaluate[0] == "eval"  # the old evaluation (of the 3-step model) set aside
    assert (cell.run_dir.parent / "0.eval-aside-1").is_dir() and progress(cell) == "finished"
    shorter = _grid(stub_env, seeds=[0], steps=2)  # fewer steps than the run trained: refused
    assert _cli([shorter, "--no-progress"], monkeypatch) == 1
    assert "was trained for 5 game steps, the grid asks 2" in capsys.readouterr().err


def test_report_names_seeds_that_trained_different_steps(stub_env):
    path = _grid(stub_env, seeds=[0, 1])
    assert _sweep(path).count("finished") == 2
    c0, c1 = expand(load_grid(path))
    status = json.loads((c1.run_dir / "status.json").read_text())
    (c1.run_dir / "status.json").write_text(json.dumps({**status, "game_steps": 5}))
    dest = stub_env / "report"
    assert _report(stub_env / "out", dest) == 0
    md = (dest / "report.md").read_text()
    assert "Seeds that trained different game steps (status.json):\n- ppo iso K=1: 3, 5" in md


# ------------------------------------------------------------------ labels: the recipe
@pytest.mark.parametrize(
    ("warm_start", "label"),
    [("warm_start.expert=baseline", "ppo (warm start from baseline)"), ("warm_start=null", "ppo")],
)
def test_dry_run_labels_a_cell_with_its_recipe(tmp_path, capsys, warm_start, label):
    pytest.importorskip("stable_baselines3")
    path = _grid(tmp_path, seeds=[0], set={"ppo": [warm_start]})
    assert sweep_main([str(path), "--dry-run"]) == 0
    assert f"# {label} iso K=1 seed=0: new\n" in capsys.readouterr().out


def test_a_cells_results_are_read_with_or_without_the_recipe_column(tmp_path):
    from relay_gym.sweep.cell_state import _result_keys

    old_header = "idx,K,scenario,policy,R,success,T_del,D_tot,V,budget"
    line = "0,1,iso,ppo/iso/1/0,1.5,1,10,1.0,0.5,4.0"
    old, new = tmp_path / "old.csv", tmp_path / "new.csv"
    old.write_text(f"{old_header}\n{line}\n")  # an evaluation written before the column
    new.write_text(f"{old_header},recipe\n{line},warm start from planner\n")
    key = ("iso", 1, "ppo/iso/1/0", 0)
    assert _result_keys(old) == _result_keys(new) == ({key}, False, "")
    new.write_text(f"{old_header},recipe\n{line}\n")  # a line without the header's recipe
    assert _result_keys(new)[2] == f"{new}, line 2: not a results line"


def test_dry_run_shows_the_grids_warm_start_in_the_label_and_the_command(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    path = _grid(tmp_path, seeds=[0], algorithms=[{"algo": "ppo", "warm_start": "planner"}])
    assert sweep_main([str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "# ppo (warm start from planner) iso K=1 seed=0: new\n" in out
    assert " --warm-start planner --no-progress\n" in out


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"algo": "maddpg", "warm_start": "planner"}, "--warm-start: maddpg takes no warm start"),
        (
            {"algo": "ppo", "warm_start": "planner", "set": ["warm_start.expert=baseline"]},
            "--warm-start planner: --set warm_start.expert=baseline names the expert 'baseline'",
        ),
    ],
)
def test_a_warm_start_relay_train_would_refuse_is_one_line_at_the_grid_check(
    tmp_path, capsys, entry, message
):
    path = _grid(tmp_path, seeds=[0], algorithms=[entry])
    with pytest.raises(SystemExit) as info:
        sweep_main([str(path), "--dry-run"])
    err = capsys.readouterr().err
    assert info.value.code == 2 and err.count("\n") == 1
    assert f"algorithms[{entry['algo']}] at iso K=1: relay-train would refuse the cell: " in err
    assert message in err


# ------------------------------------------------------------------ 13. size
def test_a_huge_grid_is_capped_and_its_dry_run_streams(tmp_path, capsys):
    path = _grid(tmp_path, agents=list(range(1, 101)), seeds=list(range(10_000)))
    with pytest.raises(SystemExit) as info:
        sweep_main([str(path), "--dry-run"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "1,000,000 cells, more than the cap of 10,000" in err and "--force" in err
    grid = load_grid(path)
    lines = plan_lines(iter_cells(grid))
    assert isinstance(lines, types.GeneratorType)  # nothing built before the first line
    first = list(itertools.islice(lines, 3))
    assert first[0] == "# ppo iso K=1 seed=0: new" and first[1].startswith("relay-train ")
    assert grid.n_cells == 1_000_000
    small = _grid(tmp_path, seeds=list(range(1_001)))
    assert sweep_main([str(small), "--dry-run"]) == 0
    captured = capsys.readouterr()
    assert "warning: grid" in captured.err and "has 1,001 cells (more than 1,000)" in captured.err
    assert captured.out.count("relay-train --algo") == 1_001
