"""relay-eval under concurrent writers, reordered and interrupted runs, signals and broken policies.

What is expected comes from the harness's contract (README "Guarantees", issue 9): one writer per
run folder, every (scenario, K, policy, idx) once in results.csv, results and summary that do not
depend on the order chunks finish in, workers that end with their parent, and one clear line (no
traceback) naming the policy and the phase for a policy that cannot play.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from relay_gym.evaluation import cli as eval_cli
from relay_gym.evaluation import runner
from relay_gym.evaluation.paired import summarize_paired
from relay_gym.evaluation.results import read_results

ROOT = Path(__file__).resolve().parents[2]
SMALL = ["--scenario", "iso", "--agents", "2", "--no-progress"]


def _data_lines(path: Path) -> list[str]:
    return path.read_text().splitlines()[1:]


def _run(argv: list[str]) -> int:
    return eval_cli.main([str(a) for a in argv])


# ------------------------------------------------------------------ 1. one writer, no duplicates
def _start_eval(out: Path, *extra: str) -> subprocess.Popen:
    """A relay-eval run in its own process (and session, so the test can clean up after it)."""
    argv = [sys.executable, "-m", "relay_gym.evaluation.cli", "--out", str(out), *extra]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(argv, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)  # fmt: skip


def _wait_for(predicate, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def _stop(proc: subprocess.Popen) -> tuple[str, str]:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    return proc.communicate(timeout=30)


LONG_RUN = ("--policy", "random", "--no-baseline", "--scenario", "all", "--agents", "3",
            "--n-states", "6000", "--no-progress")  # fmt: skip


def test_a_second_writer_is_refused_at_once(tmp_path, capsys):
    out = tmp_path / "run"
    first = _start_eval(out, *LONG_RUN, "--workers", "1")
    try:
        # the first run holds the folder once it has written results.csv's header
        _wait_for(lambda: (out / "results.csv").exists(), 60, "the first run to open the folder")
        t0 = time.monotonic()
        with pytest.raises(SystemExit) as exc:
            _run(["--policy", "passive", "--no-baseline", *SMALL, "--n-states", "3",
                  "--out", out])  # fmt: skip
        assert exc.value.code == 2
        assert time.monotonic() - t0 < 5  # refused at once, not after waiting for the other run
        err = capsys.readouterr().err
        assert "another relay-eval" in err and str(out) in err
        assert first.poll() is None  # the first run goes on
    finally:
        _stop(first)
    assert not any(",passive," in line for line in _data_lines(out / "results.csv"))


def test_identical_duplicated_rows_are_removed_on_reopening_and_reported(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["--policy", "passive", "--no-baseline", *SMALL, "--n-states", "5", "--out", out]
    assert _run(argv) == 0
    lines = _data_lines(out / "results.csv")
    assert len(lines) == 5
    with open(out / "results.csv", "a") as fh:  # what two writers on one folder used to leave
        fh.write("".join(line + "\n" for line in lines))
    capsys.readouterr()
    assert _run(argv) == 0
    text = capsys.readouterr()
    assert "5 duplicated" in text.out + text.err
    assert sorted(_data_lines(out / "results.csv")) == sorted(lines)
    summary = (out / "summary.csv").read_text().splitlines()
    n_col = summary[0].split(",").index("n")
    assert summary[1].split(",")[n_col] == "5"  # counted once


def test_conflicting_duplicated_rows_are_refused_naming_the_key(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["--policy", "passive", "--no-baseline", *SMALL, "--n-states", "3", "--out", out]
    assert _run(argv) == 0
    first = _data_lines(out / "results.csv")[0].split(",")
    first[8] = repr(float(first[8]) + 1.0)  # the same state with another V
    with open(out / "results.csv", "a") as fh:
        fh.write(",".join(first) + "\n")
    with pytest.raises(SystemExit) as exc:
        _run(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"('iso', 2, 'passive', {first[0]})" in err and "lines 2 and 5" in err


@pytest.mark.parametrize(
    "column, value",
    [("V", "nan"), ("R", "-1.0"), ("success", "2"), ("budget", "inf"), ("scenario", "moon")],
)
def test_a_bad_value_in_results_csv_is_refused_naming_line_and_column(
    tmp_path, capsys, column, value
):
    out = tmp_path / "run"
    argv = ["--policy", "passive", "--no-baseline", *SMALL, "--n-states", "3", "--out", out]
    assert _run(argv) == 0
    path = out / "results.csv"
    header, *lines = path.read_text().splitlines()
    fields = lines[1].split(",")
    fields[header.split(",").index(column)] = value
    lines[1] = ",".join(fields)
    path.write_text("\n".join([header, *lines]) + "\n")
    with pytest.raises(SystemExit) as exc:
        _run(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "line 3" in err and repr(column) in err and "Traceback" not in err


# ------------------------------------------------------------------ 2. order-free results
ORDER_RUN = ["--policy", "random", "passive", "--no-baseline", "--scenario", "iso", "dir",
             "--agents", "2", "--n-states", "1100", "--workers", "1", "--no-progress",
             "--bootstrap", "300"]  # fmt: skip


def test_results_and_summary_do_not_depend_on_the_order_chunks_finish(tmp_path, monkeypatch):
    straight, reverse = tmp_path / "straight", tmp_path / "reverse"
    assert _run(ORDER_RUN + ["--out", straight]) == 0
    real = eval_cli.run_chunks
    monkeypatch.setattr(eval_cli, "run_chunks", lambda chunks, *a, **k: real(chunks[::-1], *a, **k))
    assert _run(ORDER_RUN + ["--out", reverse]) == 0
    for name in ("results.csv", "summary.csv", "results_paired.csv"):
        assert (straight / name).read_bytes() == (reverse / name).read_bytes(), name


def test_two_workers_write_the_bytes_of_one(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    assert _run(ORDER_RUN + ["--out", one]) == 0
    pool = [a if a != "1" or ORDER_RUN[i - 1] != "--workers" else "2"
            for i, a in enumerate(ORDER_RUN)]  # fmt: skip
    assert "2" in pool
    assert _run(pool + ["--out", two]) == 0
    for name in ("results.csv", "summary.csv", "results_paired.csv"):
        assert (one / name).read_bytes() == (two / name).read_bytes(), name


def test_a_resumed_run_writes_the_bytes_of_a_clean_one(tmp_path, monkeypatch, capsys):
    clean, cut = tmp_path / "clean", tmp_path / "cut"
    assert _run(ORDER_RUN + ["--out", clean]) == 0
    real = runner.play_chunk
    played: list[int] = []

    def cut_after_two(chunk):
        if len(played) == 2:
            raise KeyboardInterrupt
        played.append(int(chunk.idx[0]))
        return real(chunk)

    real_run = eval_cli.run_chunks
    monkeypatch.setattr(eval_cli, "run_chunks",
                        lambda chunks, *a, **k: real_run(chunks[::-1], *a, **k))  # fmt: skip
    monkeypatch.setattr(runner, "play_chunk", cut_after_two)
    assert _run(ORDER_RUN + ["--out", cut]) == 130
    monkeypatch.setattr(runner, "play_chunk", real)
    assert _run(ORDER_RUN + ["--out", cut]) == 0
    for name in ("results.csv", "summary.csv"):
        assert (clean / name).read_bytes() == (cut / name).read_bytes(), name


def test_summary_statistics_do_not_depend_on_row_order(tmp_path):
    out = tmp_path / "run"
    argv = ["--policy", "random", *SMALL, "--n-states", "60", "--out", out, "--bootstrap", "50"]
    assert _run(argv) == 0
    table = read_results(out / "results.csv")
    groups = [("iso", 2, p, np.arange(60)) for p in ("baseline", "random")]
    ordered = summarize_paired(table, groups, n_resamples=200, seed=3)
    perm = np.random.default_rng(0).permutation(table["idx"].shape[0])
    shuffled = summarize_paired({k: v[perm] for k, v in table.items()}, groups,
                                n_resamples=200, seed=3)  # fmt: skip
    assert shuffled == ordered


# ------------------------------------------------------------------ 3. signals and orphans
def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc)."""
    found, frontier = set(), {pid}
    while frontier:
        kids = set()
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            fields = stat[stat.rfind(")") + 2 :].split()
            if fields[0] != "Z" and int(fields[1]) in frontier:
                kids.add(int(entry.name))
        kids -= found
        found |= kids
        frontier = kids
    return found


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            continue
        if state[state.rfind(")") + 2] != "Z":
            alive.add(pid)
    return alive


needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


def _start_pool_run(out: Path) -> tuple[subprocess.Popen, set[int]]:
    proc = _start_eval(out, *LONG_RUN, "--workers", "2")
    # two workers and the resource tracker
    _wait_for(lambda: len(_children(proc.pid)) >= 3 or proc.poll() is not None, 90, "workers")
    _wait_for(lambda: len(_data_lines(out / "results.csv")) > 0 or proc.poll() is not None, 90,
              "a first chunk")  # fmt: skip
    assert proc.poll() is None, proc.communicate()
    return proc, _children(proc.pid)


@needs_proc
@pytest.mark.slow
def test_workers_end_when_relay_eval_is_killed(tmp_path):
    proc, workers = _start_pool_run(tmp_path / "run")
    try:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        assert proc.returncode == -signal.SIGKILL
        assert workers  # the pool's processes were seen before the kill
        deadline = time.monotonic() + 15
        while _alive(workers) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not _alive(workers), f"workers {sorted(_alive(workers))} outlived relay-eval"
    finally:
        for pid in _alive(workers):
            os.kill(pid, signal.SIGKILL)
        _stop(proc)


@needs_proc
@pytest.mark.slow
def test_sigterm_stops_like_ctrl_c(tmp_path):
    out = tmp_path / "run"
    proc, workers = _start_pool_run(out)
    try:
        os.kill(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 128 + signal.SIGTERM
        assert "interrupted" in err and "Run the same command again" in err
        assert "Traceback" not in err
        _wait_for(lambda: not _alive(workers), 15, f"the workers {workers} to end")
    finally:
        for pid in _alive(workers):
            os.kill(pid, signal.SIGKILL)
        _stop(proc)
    lines = _data_lines(out / "results.csv")
    assert lines and len(lines) % 500 == 0  # whole chunks only
    keys = [tuple(line.split(",")[:4]) for line in lines]
    assert len(set(keys)) == len(keys)


# ------------------------------------------------------------------ 4. policies checked first
def _entry(name: str) -> str:
    return f"tests.reliability_policies:{name}"


@pytest.mark.parametrize(
    "name, phase",
    [
        ("raises_when_built", "building it"),
        ("no_arguments", "building it"),
        ("raises_in_reset", "reset_batch"),
        ("raises_in_first_act", "act_batch"),
        ("wrong_shape", "expected (3, 2, 2)"),
        ("nan_actions", "NaN"),
    ],
)
def test_a_broken_policy_is_refused_before_any_row_is_written(tmp_path, capsys, name, phase):
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        _run(["--policy", _entry(name), *SMALL, "--n-states", "3", "--out", out])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("relay-eval: error: policy 'tests.reliability_policies:")
    assert name in err and phase in err
    assert not (out / "results.csv").exists()  # not even the baseline's rows


def test_a_policy_failing_during_play_gives_one_line_naming_it(tmp_path, capsys):
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        _run(["--policy", _entry("raises_later"), "--no-baseline", *SMALL, "--n-states", "3",
              "--out", out])  # fmt: skip
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1
    assert "raises_later" in err and "while playing" in err and "the network exploded" in err


def test_a_truncated_model_file_is_one_clear_line(tmp_path, capsys):
    import zipfile

    zip_path = tmp_path / "m.zip"  # a zip whose model parts are cut off: not a ValueError in SB3
    with zipfile.ZipFile(zip_path, "w") as zf:
        zf.writestr("policy.pth", b"cut")
    meta = {"format": "relay-gym-sb3", "version": 1, "algorithm": "PPO", "view": "slot",
            "scenario": "iso", "n_agents": 2, "observation": "local",
            "with_global_state": False, "action_type": "continuous"}  # fmt: skip
    (tmp_path / "m.meta.json").write_text(json.dumps(meta))
    with pytest.raises(SystemExit) as exc:
        _run(["--policy", zip_path, *SMALL, "--n-states", "3", "--out", tmp_path / "run"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1
    assert str(zip_path) in err and "building it" in err


def test_a_model_whose_metadata_has_the_wrong_action_type_is_refused_before_any_row(
    tmp_path, capsys
):
    from stable_baselines3 import PPO

    from relay_gym.envs.sb3_vec_env import slot_vec_env
    from relay_gym.models.sb3 import meta_path, save_sb3_model

    venv = slot_vec_env(2, n_agents=2, action_type="continuous")  # Box actions (2,) per drone
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=8, policy_kwargs={"net_arch": [4]},
                device="cpu", seed=0)  # fmt: skip
    path = save_sb3_model(model, tmp_path / "m.zip", venv)  # untrained: enough to play
    meta = json.loads(meta_path(path).read_text())
    meta["action_type"] = "discrete"  # wrong: the model outputs two floats per drone
    meta_path(path).write_text(json.dumps(meta))
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        _run(["--policy", path, *SMALL, "--n-states", "3", "--out", out])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1
    assert str(path) in err and "act_batch" in err
    assert not (out / "results.csv").exists()  # the baseline's rows are not written either


def test_a_worker_that_dies_is_one_clear_line(tmp_path, capsys):
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        _run(["--policy", _entry("dies_in_a_worker"), "--no-baseline", *SMALL, "--n-states",
              "1000", "--workers", "2", "--out", out])  # fmt: skip
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1
    assert "worker" in err and "Run the same command again" in err
