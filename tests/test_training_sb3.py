"""relay-train end to end: every SB3 algorithm x view trains a few hundred game steps into a run
folder that relay-eval plays; TensorBoard scalars; resume after SIGTERM; bad arguments."""

import csv
import glob
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from relay_gym.evaluation.cli import main as eval_main  # noqa: E402
from relay_gym.training.cli import main as train_main  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
TINY = ["eval.every=200", "eval.n_states=8", "checkpoint_every=200", "n_games=4",
        "hyperparams.policy_kwargs.net_arch=[16,16]"]  # fmt: skip
ON_POLICY_TINY = ["hyperparams.n_steps=16", "hyperparams.batch_size=64"]
OFF_POLICY_TINY = ["hyperparams.learning_starts=50", "hyperparams.buffer_size=2000",
                   "hyperparams.batch_size=32"]  # fmt: skip


def _scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    timed: dict[str, list[tuple[float, int, float]]] = {}
    for d in sorted(glob.glob(str(run / "tb" / "*"))):
        ea = EventAccumulator(d, size_guidance={"scalars": 0})
        ea.Reload()
        for tag in ea.Tags()["scalars"]:
            events = ((e.wall_time, e.step, e.value) for e in ea.Scalars(tag))
            timed.setdefault(tag, []).extend(events)
    # in the order they were written (a resumed run's event file need not be read after the
    # first one's)
    return {tag: [(step, value) for _, step, value in sorted(ev)] for tag, ev in timed.items()}


def _eval_rows(run: Path, out: Path, K: int) -> list[dict]:
    rc = eval_main(["--policy", str(run), "--agents", str(K), "--scenario", "iso",
                    "--n-states", "6", "--out", str(out), "--no-progress"])  # fmt: skip
    assert rc == 0
    with open(out / "results.csv") as f:
        return [r for r in csv.DictReader(f) if r["policy"] == str(run)]


CASES = [
    ("ppo", "slot", "local", ON_POLICY_TINY),
    ("ppo", "game", "local", ON_POLICY_TINY),
    ("ppo", "slot", "global", ON_POLICY_TINY),
    ("a2c", "slot", "local", ["hyperparams.n_steps=8"]),
    ("a2c", "game", "local", ["hyperparams.n_steps=8"]),
    ("sac", "slot", "local", OFF_POLICY_TINY),
    ("sac", "game", "local", OFF_POLICY_TINY),
    ("td3", "slot", "local", OFF_POLICY_TINY),
    ("td3", "game", "local", OFF_POLICY_TINY),
]


@pytest.mark.parametrize("algo,view,critic,extra", CASES, ids=[f"{a}-{v}-{c}" for a, v, c, _ in
                                                               CASES])  # fmt: skip
def test_each_algorithm_and_view_trains_and_evaluates(tmp_path, algo, view, critic, extra):
    run = tmp_path / "run"
    K = 2
    rc = train_main(["--algo", algo, "--view", view, "--critic", critic, "--agents", str(K),
                     "--steps", "400", "--seed", "1", "--out", str(run), "--no-progress",
                     "--set", *TINY, *extra])  # fmt: skip
    assert rc == 0
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "finished" and status["game_steps"] >= 400
    meta = json.loads((run / "final_model.meta.json").read_text())
    assert meta["view"] == view and meta["n_agents"] == K
    assert meta["with_global_state"] == (critic == "global")
    assert meta["action_type"] == ("discrete" if algo in ("ppo", "a2c") else "continuous")
    assert (run / "best_model.zip").exists()
    assert sorted(p.name for p in (run / "checkpoints").glob("*.zip"))[0] == "step_000000000200.zip"
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    assert cfg["settings"]["algo"] == algo and cfg["settings"]["steps"] == 400
    assert "stable-baselines3" in cfg["versions"] and cfg["command"][0] == "relay-train"
    rows = _eval_rows(run, tmp_path / "eval", K)
    assert len(rows) == 6  # the first 6 fixed states, played from the run folder


def test_global_critic_sees_only_the_global_state(tmp_path):
    # The actor reads the drone's observation, the critic the global state: changing the global
    # part of a slot observation changes the value, never the action distribution.
    import torch
    from stable_baselines3 import PPO

    from relay_gym.core.config import RelayConfig
    from relay_gym.training.envs import training_vec_env
    from relay_gym.training.policies import GlobalCriticPolicy

    env = training_vec_env("slot", 2, RelayConfig(n_agents=3), action_type="discrete",
                           with_global_state=True, seed=0)  # fmt: skip
    model = PPO(GlobalCriticPolicy, env, n_steps=8, batch_size=16, device="cpu",
                policy_kwargs={"agent_obs_size": env.agent_obs_size, "net_arch": [8]})  # fmt: skip
    obs = torch.as_tensor(env.reset())
    other = obs.clone()
    other[:, env.agent_obs_size :] += 1.0
    pol = model.policy
    with torch.no_grad():
        p1 = pol.get_distribution(obs).distribution.probs
        p2 = pol.get_distribution(other).distribution.probs
        v1, v2 = pol.predict_values(obs), pol.predict_values(other)
    torch.testing.assert_close(p1, p2)
    assert not torch.allclose(v1, v2)
    own = obs.clone()
    own[:, 0] += 1.0
    with torch.no_grad():
        assert torch.allclose(pol.predict_values(own), v1)


def test_tensorboard_holds_the_relay_scalars(tmp_path):
    run = tmp_path / "run"
    rc = train_main(["--algo", "ppo", "--agents", "2", "--steps", "600", "--out", str(run),
                     "--no-progress", "--set", *TINY, *ON_POLICY_TINY, "aids.bonus.share=0.5",
                     "aids.curriculum.share=0.5"])  # fmt: skip
    assert rc == 0
    s = _scalars(run)
    for tag in ("rollout/success_rate", "rollout/V_mean", "rollout/T_del_mean",
                "rollout/D_tot_mean", "train/shaping_on", "train/curriculum_progress",
                "eval/success_rate", "eval/V_mean", "eval/V_over_baseline",
                "train/policy_gradient_loss"):  # fmt: skip
        assert tag in s, tag
    # slot view, K = 2: SB3's step is 2 x game steps; the bonus is on below 300 game steps
    for step, value in s["train/shaping_on"]:
        assert value == float(step / 2 < 300)
    for step, value in s["train/curriculum_progress"]:
        assert value == pytest.approx(min(step / 2 / 300, 1.0))
    # the learning-curve figure reads the same logs (game steps = SB3 steps / K)
    from relay_gym.evaluation.plot_cli import plot_main
    from relay_gym.training.curves import read_curves

    curves = read_curves(run)
    assert curves["eval/success_rate"].steps.tolist() == [st / 2 for st, _ in
                                                         s["eval/success_rate"]]  # fmt: skip
    assert plot_main(["learning-curve", str(run), "--out", str(tmp_path / "lc")]) == 0
    assert (tmp_path / "lc.png").stat().st_size > 0 and (tmp_path / "lc.pdf").exists()


@pytest.mark.slow
def test_sigterm_checkpoints_and_resume_continues_steps_and_schedules(tmp_path):
    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "relay_gym.training.cli", "--algo", "ppo", "--agents", "2",
           "--steps", "2000", "--out", str(run), "--no-progress", "--set", *TINY,
           *ON_POLICY_TINY, "eval.every=100000", "aids.bonus.share=0.5"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not list((run / "checkpoints").glob("step_*.zip")) and time.time() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "interrupted" and 0 < status["game_steps"] < 2000
    stopped = status["game_steps"]
    # a started run is not restarted without --resume
    with pytest.raises(SystemExit):
        train_main(cmd[3:])
    assert train_main([*cmd[3:], "--resume"]) == 0
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "finished" and status["game_steps"] >= 2000
    s = _scalars(run)
    assert len(list((run / "tb").iterdir())) == 1  # one TensorBoard run, continued
    counted = [v for _, v in s["train/game_steps"]]  # game steps, before and after the stop
    assert counted == sorted(counted) and counted[-1] >= 2000
    assert min(v for v in counted if v > stopped) <= stopped + 64  # one rollout: 16 x 4 games
    for step, value in s["train/shaping_on"]:  # on below 1000 game steps, in both parts
        assert value == float(step / 2 < 1000)
    # a finished run is not overwritten
    with pytest.raises(SystemExit):
        train_main(cmd[3:])


@pytest.mark.parametrize(
    "args,message",
    [
        (["--algo", "sac", "--action-type", "discrete"], "needs --action-type continuous"),
        (["--algo", "sac", "--critic", "global"], "only for ppo and a2c"),
        (["--algo", "ppo", "--critic", "global", "--view", "game"], "only for --view slot"),
        (["--algo", "ppo", "--steps", "0"], "--steps"),
        (["--algo", "ppo", "--set", "nokey"], "expected key=value"),
        (["--algo", "ppo", "--set", "hyperparams.bogus=1"], "hyperparams for PPO"),
        (["--algo", "ppo", "--set", "seed=3"], "command-line option"),
        (["--algo", "ppo", "--hyperparams", "missing.yaml"], "does not exist"),
        (["--algo", "ppo", "--resume"], "holds no run"),
        (["--algo", "ppo", "--set", "aids.bonus.share=2"], "share"),
    ],
)
def test_bad_arguments_get_clear_errors(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        train_main([*args, "--out", str(tmp_path / "r"), "--no-progress"])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_shipped_hyperparameter_file_turns_the_aids_on():
    from relay_gym.training.settings import TrainArgs, resolve_settings

    path = str(REPO / "train/ppo_slot_iso_K3.yaml")
    s = resolve_settings(TrainArgs(algo="ppo", hyperparams=path))
    assert s["aids"]["bonus"]["share"] == pytest.approx(1 / 3)
    assert s["aids"]["curriculum"] == {"share": 0.5, "start": 0.5, "end": 2.0}
    assert s["view"] == "slot" and s["action_type"] == "discrete"
    assert np.isclose(s["hyperparams"]["gamma"], 0.99)
