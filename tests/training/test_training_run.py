"""relay_gym.training.run, monitor and cli: one writer per run folder, what a folder allows,
atomic saves, resume falling back to the newest checkpoint that loads, TensorBoard purge,
failures before the first checkpoint, a second signal, corrupt config.yaml."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest

from relay_gym.training import run as run_module
from relay_gym.training.monitor import RunMonitor
from relay_gym.training.run import RunFolder, TrainLock
from relay_gym.training.settings import RunSettings
from relay_gym.training.signals import GracefulStop, StopNow


def _tiny_ppo(out: Path, sb3_tiny: list[str], *extra: str, steps: int = 400) -> list[str]:
    return ["--algo", "ppo", "--agents", "2", "--steps", str(steps), "--seed", "1", "--out",
            str(out), "--set", *sb3_tiny, *extra]  # fmt: skip


# ------------------------------------------------------------------------- folders
def test_a_second_writer_is_refused_before_it_writes(tmp_path, relay_train, sb3_tiny, capsys):
    out = tmp_path / "run"
    out.mkdir()
    holder = TrainLock(out).acquire()  # another relay-train holds the folder
    try:
        assert relay_train(*_tiny_ppo(out, sb3_tiny)) == 2
    finally:
        holder.release()
    err = capsys.readouterr().err
    assert f"another relay-train (pid {os.getpid()})" in err
    assert sorted(p.name for p in out.iterdir()) == ["relay-train.lock"]


def test_folder_states(tmp_path) -> None:
    folder = RunFolder(tmp_path / "new")
    assert folder.check_new() is False  # missing: a new run
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="is a file"):
        RunFolder(tmp_path / "file").check_new()
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not a relay-train run"):
        RunFolder(other).check_new()
    started = tmp_path / "started"
    (started / "checkpoints").mkdir(parents=True)
    (started / "config.yaml").write_text("settings: {algo: ppo}\n")
    assert RunFolder(started).check_new() is True  # no checkpoint yet: replaced
    (started / "checkpoints" / "step_000000000200.zip").write_bytes(b"x")
    with pytest.raises(ValueError, match="continue it with --resume"):
        RunFolder(started).check_new()
    (started / "status.json").write_text(json.dumps({"state": "finished", "game_steps": 9}))
    with pytest.raises(ValueError, match="holds a finished run"):
        RunFolder(started).check_new()


def test_out_on_a_file_is_a_clear_error(tmp_path, relay_train, sb3_tiny, capsys) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    assert relay_train(*_tiny_ppo(f, sb3_tiny)) == 2
    assert "is a file" in capsys.readouterr().err and f.read_text() == "x"
    assert relay_train(*_tiny_ppo(f / "run", sb3_tiny)) == 2


@pytest.mark.parametrize("text,message", [
    ("", "corrupt or empty"),
    ("settings: [\n", "not YAML"),
    ("settings: {algo: ppo, n_game: 3}\n", "n_game"),
    ("settings: {algo: ppo, eval: {every: 0}}\n", "eval.every"),
])  # fmt: skip
def test_a_corrupt_config_is_a_clear_error_on_resume(tmp_path, relay_train, capsys, text,
                                                      message) -> None:  # fmt: skip
    out = tmp_path / "run"
    (out / "checkpoints").mkdir(parents=True)
    (out / "config.yaml").write_text(text)
    assert relay_train("--algo", "ppo", "--out", out, "--resume") == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert (out / "config.yaml").read_text() == text


# ------------------------------------------------------------------------- failures
def test_a_run_failing_before_its_first_checkpoint_leaves_a_usable_folder(
    tmp_path, relay_train, sb3_tiny, capsys, monkeypatch
) -> None:
    from relay_gym.training import sb3_train

    def boom(self, lifecycle):  # noqa: ANN001, ANN202
        raise RuntimeError("the disk is full")

    monkeypatch.setattr(sb3_train.SB3Adapter, "learn", boom)
    out = tmp_path / "run"
    assert relay_train(*_tiny_ppo(out, sb3_tiny)) == 1
    err = capsys.readouterr().err
    assert "RuntimeError: the disk is full" in err and "Traceback" not in err
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "failed" and status["game_steps"] == 0
    assert "the disk is full" in status["error"]
    monkeypatch.undo()
    # --resume restarts it from step 0 with its saved settings
    assert relay_train("--algo", "ppo", "--out", out, "--resume") == 0
    assert "restarting it from step 0" in capsys.readouterr().err
    assert json.loads((out / "status.json").read_text())["state"] == "finished"


def test_a_rerun_replaces_a_run_without_checkpoint(tmp_path, relay_train, sb3_tiny) -> None:
    out = tmp_path / "run"
    (out / "tb").mkdir(parents=True)
    (out / "config.yaml").write_text("settings: {algo: sac}\n")
    (out / "status.json").write_text(json.dumps({"state": "failed", "game_steps": 0}))
    assert relay_train(*_tiny_ppo(out, sb3_tiny, "eval.n_states=0", steps=64)) == 0
    import yaml

    assert yaml.safe_load((out / "config.yaml").read_text())["settings"]["algo"] == "ppo"


def test_a_second_signal_stops_at_once_with_a_sane_status(
    tmp_path, relay_train, sb3_tiny, capsys, monkeypatch
) -> None:
    from relay_gym.training import sb3_train

    def stopped(self, lifecycle):  # noqa: ANN001, ANN202
        # a checkpoint at 200 game steps was written, then a second signal came
        lifecycle.run.checkpoint_path(200).write_bytes(b"model")
        lifecycle.run.set_status("running", 256, best_eval_V=0.5)
        raise StopNow(signal.SIGINT)

    monkeypatch.setattr(sb3_train.SB3Adapter, "learn", stopped)
    out = tmp_path / "run"
    assert relay_train(*_tiny_ppo(out, sb3_tiny)) == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err and "newest checkpoint is at 200" in err
    status = json.loads((out / "status.json").read_text())
    assert status == {"state": "interrupted", "game_steps": 200, "best_eval_V": 0.5}


def test_graceful_stop_flags_the_first_signal_and_raises_on_the_second() -> None:
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with GracefulStop() as stop:
            os.kill(os.getpid(), signal.SIGINT)
            assert stop.requested and stop.signal == signal.SIGINT
            with pytest.raises(StopNow):
                os.kill(os.getpid(), signal.SIGTERM)
        # the run is exiting: later signals are ignored, not a traceback at the exit
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        os.kill(os.getpid(), signal.SIGINT)
        with GracefulStop() as calm:
            pass
        assert not calm.requested
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)
    assert signal.getsignal(signal.SIGINT) is before[signal.SIGINT]


def test_sighup_asks_for_a_stop_like_sigint() -> None:
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    try:
        with GracefulStop() as stop:
            os.kill(os.getpid(), signal.SIGHUP)  # the terminal closed: stop at a checkpoint
            assert stop.requested and stop.signal == signal.SIGHUP
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)


# ------------------------------------------------------------------------- checkpoints
def test_a_save_cut_off_leaves_the_previous_model(tmp_path, small_config) -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from relay_gym.models.sb3 import save_sb3_model
    from relay_gym.training.envs import training_vec_env

    env = training_vec_env("slot", 2, small_config, action_type="discrete", seed=0)
    model = PPO("MlpPolicy", env, n_steps=8, batch_size=16, device="cpu",
                policy_kwargs={"net_arch": [8]})  # fmt: skip
    path = save_sb3_model(model, tmp_path / "m.zip", env)
    good = path.read_bytes()

    def full_disk(p, *a, **k):  # noqa: ANN001, ANN002, ANN003, ANN202
        Path(p).write_bytes(b"PK\x03\x04 half a model")
        raise OSError(28, "No space left on device")

    model.save = full_disk
    with pytest.raises(OSError):
        save_sb3_model(model, tmp_path / "m.zip", env)
    assert path.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.meta.json", "m.zip"]


def test_resume_skips_a_broken_checkpoint_and_says_so(tmp_path, relay_train, sb3_tiny,
                                                      capsys) -> None:  # fmt: skip
    out = tmp_path / "run"
    assert relay_train(*_tiny_ppo(out, sb3_tiny)) == 0
    ckpts = sorted((out / "checkpoints").glob("step_*.zip"))
    # rollouts of 16 steps x 4 games = 64 game steps: the checkpoints due at 200 and 400 are
    # written at the rollout ends 256 and 448 (the last step)
    assert [p.name for p in ckpts] == ["step_000000000256.zip", "step_000000000448.zip"]
    newest = ckpts[-1]
    newest.write_bytes(newest.read_bytes()[:4096])  # what a full disk left (issue 22)
    for name in ("final_model.zip", "final_model.meta.json"):
        (out / name).unlink()
    (out / "status.json").write_text(json.dumps({"state": "running", "game_steps": 448}))
    capsys.readouterr()
    assert relay_train("--algo", "ppo", "--out", out, "--resume") == 0
    err = capsys.readouterr().err
    assert f"skipped checkpoint {newest.name}" in err
    assert f"from {ckpts[-2].name}" in err
    assert (out / "checkpoints" / f"{newest.name}.broken").exists()
    assert json.loads((out / "status.json").read_text())["state"] == "finished"


def test_purge_drops_the_events_after_a_step(tmp_path) -> None:
    from torch.utils.tensorboard import SummaryWriter

    from tests.conftest import read_scalars

    w = SummaryWriter(str(tmp_path / "tb" / "a"))
    for step in range(1, 11):
        w.add_scalar("x", float(step), step)
    w.close()
    assert RunFolder(tmp_path).purge_events_after(6) == 4
    assert read_scalars(tmp_path)["x"] == [(s, float(s)) for s in range(1, 7)]


# ------------------------------------------------------------------------- monitor
def test_monitor_cadences_best_v_and_aid_scalars(tmp_path) -> None:
    from relay_gym.training.settings import aids_from_dict

    aids = aids_from_dict({"bonus": {"share": 0.5}, "curriculum": {"share": 0.4}})
    s = RunSettings(algo="ppo", steps=1000, checkpoint_every=300, aids=aids)
    folder = RunFolder(tmp_path)
    m = RunMonitor(folder, s, start=600)
    assert m.next_checkpoint == 900 and m.next_eval == 50_000
    assert not m.checkpoint_due(899) and m.checkpoint_due(900)
    assert m.aid_scalars(200) == {"train/shaping_on": 1.0, "train/curriculum_progress": 0.5}
    assert m.aid_scalars(500) == {"train/shaping_on": 0.0, "train/curriculum_progress": 1.0}
    assert m.record_eval(600, -1.0) and not m.record_eval(700, -2.0) and m.record_eval(800, 0.3)
    assert m.interrupted(800) == 130
    assert folder.status() == {"state": "interrupted", "game_steps": 800, "best_eval_V": 0.3}
    # a resumed run starts from the best V its status recorded
    assert RunMonitor(folder, s, start=800).best_v == 0.3
    assert run_module.STATES == ("running", "interrupted", "failed", "finished")
