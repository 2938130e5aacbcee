"""relay-train --algo set-mappo reports its run like every relay-train run: status.json through
the RunMonitor (state, game_steps, best_eval_V, plus the set trainer's stage, frames_per_k and
best_eval_score), a SIGINT checkpoint that --resume continues, and a run folder relay-eval plays
(best model, else the newest checkpoint). Counts are worked out from the tiny settings below."""

from __future__ import annotations

import json
import os
import signal

import pytest

pytest.importorskip("torch")
pytest.importorskip("tensorboard")

from relay_gym.training.monitor import RunMonitor  # noqa: E402
from relay_gym.training.run import RunFolder  # noqa: E402
from relay_gym.training.settings import RunSettings  # noqa: E402
from tests.helpers import replayed_set_v  # noqa: E402

# 4 games x 4 steps = 16 game steps per iteration; stages of 32 game steps (two iterations)
# cycling K = 1, 2; 96 game steps in all: stages 0 (K=1), 1 (K=2), 2 (K=1); an evaluation on 4
# held-out states and a checkpoint every 32 game steps (relay-train's cadences)
HP = ["hyperparams.stage_agents=[1,2]", "hyperparams.stage_steps=32", "hyperparams.n_steps=4",
      "hyperparams.minibatches=2", "hyperparams.epochs=1", "hyperparams.hidden=8",
      "hyperparams.embed=8", "eval.n_states=4", "eval.every=32", "checkpoint_every=32",
      "warm_start=null"]  # fmt: skip
STATUS_KEYS = {
    "state",
    "game_steps",
    "best_eval_V",
    "best_eval_score",
    "stage",
    "frames_per_k",
    "elapsed_s",
    "warm_start",
}


def _argv(out) -> list[str]:  # noqa: ANN001 - a Path
    return ["--algo", "set-mappo", "--scenario", "iso", "--agents", "2", "--steps", "96",
            "--seed", "0", "--out", str(out), "--set", "n_games=4", *HP]  # fmt: skip


def _sigint_during_iteration(monkeypatch, n: int) -> None:  # noqa: ANN001 - pytest fixture
    """SIGINT to this process during the ``n``-th training iteration (1-based)."""
    from relay_gym.training import set_train

    original = set_train.ppo_iteration
    calls = {"n": 0}

    def iteration(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        calls["n"] += 1
        if calls["n"] == n:
            os.kill(os.getpid(), signal.SIGINT)
        return original(*args, **kwargs)

    monkeypatch.setattr(set_train, "ppo_iteration", iteration)


def test_set_mappo_status_sigint_resume_and_eval(tmp_path, relay_train, monkeypatch, capsys):
    from relay_gym.models.formats import run_folder_model

    out = tmp_path / "run"
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        # the signal comes in iteration 3 (stage 1, K = 2): that iteration ends, 48 game steps
        _sigint_during_iteration(monkeypatch, 3)
        assert relay_train(*_argv(out)) == 130
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)
    monkeypatch.undo()
    status = json.loads((out / "status.json").read_text())
    assert set(status) == STATUS_KEYS
    assert status["state"] == "interrupted" and status["game_steps"] == 48
    assert status["stage"] == 1 and status["frames_per_k"] == {"1": 32, "2": 16}
    # one held-out evaluation so far (at 32 game steps, K = 1 and 2): best_eval_V is its mean
    # V over the two K; replaying best_model on the same held-out states gives it again
    replayed = replayed_set_v(out / "best_model.set.pt", (1, 2), 4, 31_415)
    assert status["best_eval_V"] == pytest.approx(replayed, abs=1e-9)
    # relay-train finds the checkpoint (a started run: only --resume), relay-eval the models
    assert RunFolder(out).has_checkpoint()
    assert run_folder_model(out, announce=False).path.name == "best_model.set.pt"
    (out / "best_model.set.pt").rename(tmp_path / "aside.set.pt")
    found = run_folder_model(out, announce=False)
    assert (found.path.name, found.which) == ("step_000000000048.set.pt", "checkpoint")
    (tmp_path / "aside.set.pt").rename(out / "best_model.set.pt")
    assert relay_train(*_argv(out)) == 2  # refused without --resume
    # a newer checkpoint that does not load (cut off) is set aside; 48 is the one resumed
    (out / "checkpoints" / "checkpoint_000000000064.pt").write_bytes(b"cut off")
    # --resume: stage 1 has 16 game steps left (K = 2), then stage 2 (K = 1): 96 in all
    assert relay_train(*_argv(out), "--resume") == 0
    assert "skipped checkpoint checkpoint_000000000064.pt" in capsys.readouterr().err
    assert (out / "checkpoints" / "checkpoint_000000000064.pt.broken").read_bytes() == b"cut off"
    status = json.loads((out / "status.json").read_text())
    assert set(status) == STATUS_KEYS
    assert (status["state"], status["game_steps"], status["stage"]) == ("finished", 96, 3)
    assert status["frames_per_k"] == {"1": 64, "2": 32}
    assert isinstance(status["best_eval_V"], float)
    names = sorted(p.name for p in (out / "checkpoints").glob("checkpoint_*.pt"))
    assert names == [f"checkpoint_{n:012d}.pt" for n in (32, 48, 64, 96)]
    capsys.readouterr()


def test_monitor_judges_best_by_a_score_when_given(tmp_path) -> None:
    folder = RunFolder(tmp_path)
    m = RunMonitor(folder, RunSettings(algo="set-mappo", steps=1000))
    assert m.record_eval(100, 2.0, score=0.5)  # the first is the best
    assert not m.record_eval(200, 3.0, score=0.4)  # higher V, lower score: not the best
    assert m.record_eval(300, 1.0, score=0.6)  # lower V, higher score: the best
    assert (m.best_v, m.best_score) == (1.0, 0.6)
    assert m.interrupted(300) == 130
    assert folder.status() == {"state": "interrupted", "game_steps": 300, "best_eval_V": 1.0,
                               "best_eval_score": 0.6}  # fmt: skip
    resumed = RunMonitor(folder, RunSettings(algo="set-mappo", steps=1000), start=300)
    assert (resumed.best_v, resumed.best_score) == (1.0, 0.6)
    # without a score the best stays the highest V, and no best_eval_score is written
    plain = RunMonitor(RunFolder(tmp_path / "p"), RunSettings(algo="ppo", steps=1000))
    (tmp_path / "p").mkdir()
    assert plain.record_eval(100, 2.0) and not plain.record_eval(200, 1.0)
    plain.set_running(200)
    assert plain.run.status() == {"state": "running", "game_steps": 200, "best_eval_V": 2.0}
