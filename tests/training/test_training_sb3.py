"""relay_gym.training.sb3_train through relay-train: every SB3 algorithm x view trains a few
hundred game steps into a run folder that relay-eval plays; TensorBoard scalars; resume after
SIGTERM (same run, events past the checkpoint purged); a checkpoint at the last step; bad
arguments."""

import csv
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
from tests.conftest import OFF_POLICY_TINY, ON_POLICY_TINY, SB3_TINY, read_scalars  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
TINY = SB3_TINY
_scalars = read_scalars


def _eval_rows(run: Path, out: Path, K: int) -> list[dict]:
    rc = eval_main(["--policy", str(run), "--agents", str(K), "--scenario", "iso",
                    "--n-states", "6", "--out", str(out), "--no-progress"])  # fmt: skip
    assert rc == 0
    with open(out / "results.csv") as f:
        return [r for r in csv.DictReader(f) if r["policy"] == str(run)]


CASES = [
    ("ppo", "slot", "local", ON_POLICY_TINY),
    ("ppo", "game", "local", [*ON_POLICY_TINY, "action_type=discrete"]),
    ("ppo", "slot", "global", [*ON_POLICY_TINY, "action_type=discrete"]),
    ("a2c", "slot", "local", ["hyperparams.n_steps=8"]),
    ("a2c", "game", "local", ["hyperparams.n_steps=8", "action_type=discrete"]),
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
    # game steps per iteration: a rollout of n_steps steps of the 4 games (PPO 16, A2C 8), or
    # one step of them (SAC, TD3); --steps 400 and the checkpoint due at 200 round up to it
    n_steps = next((int(e.split("=")[1]) for e in extra if e.startswith("hyperparams.n_steps")),
                   1)  # fmt: skip
    per = 4 * n_steps
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "finished" and status["game_steps"] == -(-400 // per) * per
    meta = json.loads((run / "final_model.meta.json").read_text())
    assert meta["view"] == view and meta["n_agents"] == K
    assert meta["with_global_state"] == (critic == "global")
    # the defaults table: discrete actions for PPO and A2C, continuous for SAC and TD3 (SB3's
    # have no discrete actions)
    assert meta["action_type"] == ("continuous" if algo in ("sac", "td3") else "discrete")
    assert (run / "best_model.zip").exists()
    first = -(-200 // per) * per
    assert (
        sorted(p.name for p in (run / "checkpoints").glob("*.zip"))[0] == f"step_{first:012d}.zip"
    )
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
                     "aids.curriculum.share=0.5", "action_type=discrete"])  # fmt: skip
    assert rc == 0
    s = _scalars(run)
    for tag in ("rollout/success_rate", "rollout/V_mean", "rollout/T_del_mean",
                "rollout/D_tot_mean", "train/shaping_on", "train/curriculum_progress",
                "eval/success_rate", "eval/V_mean", "eval/V_over_baseline",
                "train/policy_gradient_loss", "actor/entropy", "actor/p_stay_std",
                "actor/state_dependence"):  # fmt: skip
        assert tag in s, tag
    # the actor's diagnostics come with each evaluation: P(stay) a probability, the entropy
    # over the 9 isotropic discrete actions at most ln 9
    assert [st for st, _ in s["actor/p_stay_mean"]] == [st for st, _ in s["eval/V_mean"]]
    assert all(0.0 <= v <= 1.0 for _, v in s["actor/p_stay_mean"])
    assert all(0.0 <= v <= np.log(9) + 1e-6 for _, v in s["actor/entropy"])
    # TensorBoard's step is game steps, in the slot view too: one iteration is 16 steps of the
    # 4 games = 64 game steps, and each iteration's end logs the aids its rollout was collected
    # with (at its start, 64 game steps earlier): the bonus is on below 300 game steps
    assert [step for step, _ in s["train/shaping_on"]] == list(range(64, 640 + 1, 64))
    for step, value in s["train/shaping_on"]:
        assert value == float(step - 64 < 300)
    for step, value in s["train/curriculum_progress"]:
        assert value == pytest.approx(min((step - 64) / 300, 1.0))
    assert [step for step, _ in s["eval/V_mean"]] == [256, 448, 640]  # due at 200, 400; the end
    # the learning-curve figure reads the same logs (config.yaml: 1 TensorBoard step per game
    # step)
    from relay_gym.evaluation.learning_curves import read_curves
    from relay_gym.evaluation.plot_cli import plot_main

    curves = read_curves(run)
    assert yaml.safe_load((run / "config.yaml").read_text())["tb_steps_per_game_step"] == 1
    assert curves["eval/success_rate"].steps.tolist() == [256, 448, 640]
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
    assert stopped % 64 == 0  # the stop's checkpoint is at the end of a rollout (16 x 4 games)
    # a started run is not restarted without --resume
    with pytest.raises(SystemExit):
        train_main(cmd[3:])
    assert train_main([*cmd[3:], "--resume"]) == 0
    status = json.loads((run / "status.json").read_text())
    # exactly the game steps of an uninterrupted run: 2,000 rounded up to whole rollouts of 64
    assert status["state"] == "finished" and status["game_steps"] == 2048
    s = _scalars(run)
    assert all(p.is_file() for p in (run / "tb").iterdir())  # one TensorBoard run, continued
    # every rollout's end is logged once, in game steps, before and after the stop
    assert [step for step, _ in s["train/shaping_on"]] == list(range(64, 2048 + 1, 64))
    for step, value in s["train/shaping_on"]:  # on below 1000 game steps, in both parts
        assert value == float(step - 64 < 1000)
    # a finished run is not overwritten
    with pytest.raises(SystemExit):
        train_main(cmd[3:])


@pytest.mark.parametrize(
    "args,message",
    [
        (["--algo", "sac", "--action-type", "discrete"], "sac needs continuous actions"),
        (["--algo", "sac", "--critic", "global"], "only for a2c and ppo"),
        (["--algo", "ppo", "--critic", "global", "--view", "game"], "only for --view slot"),
        (["--algo", "ppo", "--steps", "0"], "--steps"),
        (["--algo", "ppo", "--agents", "0"], "--agents"),
        (["--algo", "ppo", "--set", "nokey"], "expected key=value"),
        (["--algo", "ppo", "--set", "hyperparams.bogus=1"], "hyperparams for PPO"),
        (["--algo", "ppo", "--set", "hyperparams.n_steps=-1"], "hyperparams for PPO"),
        (
            ["--algo", "ppo", "--set", "hyperparams.ent_coef=abc"],
            "hyperparams.ent_coef: got 'abc'; allowed: a number",
        ),
        (["--algo", "ppo", "--set", "seed=3"], "command-line option"),
        (["--algo", "ppo", "--set", "nosuchkey=1"], "nosuchkey"),
        (["--algo", "ppo", "--set", "aids=5"], "aids: got 5"),
        (["--algo", "ppo", "--hyperparams", "missing.yaml"], "does not exist"),
        (["--algo", "ppo", "--resume"], "holds no run"),
        (["--algo", "ppo", "--set", "aids.bonus.share=2"], "share"),
        (
            ["--algo", "ppo", "--view", "game", "--set", "warm_start={n_states: 5}"],
            "warm_start: only on the slot view",
        ),
        (
            [
                "--algo",
                "ppo",
                "--set",
                "hyperparams.noise_type=normal",
                "hyperparams.noise_std=0.1",
            ],
            "only for sac and td3",
        ),  # fmt: skip
        (
            [
                "--algo",
                "td3",
                "--set",
                "hyperparams.noise_type=uniform",
                "hyperparams.noise_std=0.1",
            ],
            "noise_type: got 'uniform'",
        ),  # fmt: skip
        (["--algo", "td3", "--set", "hyperparams.noise_type=normal"], "noise_std: got None"),
        (
            ["--algo", "td3", "--set", "hyperparams.noise_type=normal", "hyperparams.noise_std=-1"],
            "expected a number > 0",
        ),  # fmt: skip
        (["--algo", "sac", "--set", "hyperparams.action_noise=0.1"], "noise_type"),
    ],
)
def test_bad_arguments_get_clear_errors_and_leave_no_folder(tmp_path, capsys, args, message):
    out = tmp_path / "r"
    with pytest.raises(SystemExit) as exc:
        train_main([*args, "--out", str(out), "--no-progress"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()  # every check runs before anything is written


def test_shipped_hyperparameter_file_turns_the_aids_on():
    from relay_gym.training.loader import TrainArgs, resolve_settings

    path = str(REPO / "train/ppo_slot_iso_K3.yaml")
    s = resolve_settings(TrainArgs(algo="ppo", hyperparams=path))
    assert s.aids.bonus is not None and s.aids.bonus.share == pytest.approx(1 / 3)
    cur = s.aids.curriculum
    assert cur is not None and (cur.share, cur.start, cur.end) == (0.5, 0.5, 2.0)
    assert s.view == "slot" and s.action_type == "discrete"
    assert np.isclose(s.hyperparams["gamma"], 0.99)


def test_noise_keys_give_td3_zero_mean_noise_of_that_std_per_action_component():
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    from relay_gym.training.loader import TrainArgs, resolve_settings
    from relay_gym.training.sb3_train import _construct, _make_env, sb3_hyperparams, training_config

    for kind, cls in (("normal", NormalActionNoise),
                      ("ornstein-uhlenbeck", OrnsteinUhlenbeckActionNoise)):  # fmt: skip
        for scenario, dim in (("iso", 2), ("dir", 3)):  # dir adds the antenna turn (SPEC.md)
            args = TrainArgs(
                algo="td3",
                scenario=scenario,
                agents=2,
                overrides=[
                    *OFF_POLICY_TINY,
                    f"hyperparams.noise_type={kind}",
                    "hyperparams.noise_std=0.3",
                ],
            )
            s = resolve_settings(args)
            env = _make_env(s, training_config(s), n_games=1, seed=0)
            noise = _construct(s, env, sb3_hyperparams(s)).action_noise
            assert isinstance(noise, cls)
            assert np.array_equal(noise._mu, np.zeros(dim))
            assert np.array_equal(noise._sigma, np.full(dim, 0.3))


# ------------------------------------------------------------------------- resume
def _tiny(run: Path, *extra: str, steps: int = 400) -> list[str]:
    return ["--algo", "ppo", "--agents", "2", "--steps", str(steps), "--seed", "1", "--out",
            str(run), "--no-progress", "--set", *TINY, *ON_POLICY_TINY, *extra]  # fmt: skip


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory) -> Path:
    """A finished tiny PPO run (K = 2, 400 game steps, checkpoints every 200)."""
    run = tmp_path_factory.mktemp("finished") / "run"
    assert train_main(_tiny(run)) == 0
    return run


@pytest.mark.parametrize(
    "change,named",
    [
        (["--algo", "a2c"], "algo ('ppo' -> 'a2c')"),
        (["--algo", "mappo"], "algo ('ppo' -> 'mappo')"),
        (["--agents", "4"], "agents (2 -> 4)"),
        (["--scenario", "dir-jam"], "scenario ('iso' -> 'dir-jam')"),
        (["--seed", "2"], "seed (1 -> 2)"),
        (["--set", "eval.n_states=20"], "eval.n_states (8 -> 20)"),
        (["--hyperparams", str(REPO / "train/aids_paper.yaml")], "aids.bonus (None -> "),
        (["--steps", "100"], "steps (400 -> 100)"),
    ],
)
def test_resume_refuses_a_changed_run_and_leaves_its_files(finished_run, capsys, change, named):
    before = {p: p.read_bytes() for p in (finished_run / "config.yaml", finished_run /
                                          "status.json")}  # fmt: skip
    algo = change[1] if change[0] == "--algo" else "ppo"
    rest = change if change[0] != "--algo" else []
    with pytest.raises(SystemExit) as exc:
        train_main(["--algo", algo, "--out", str(finished_run), "--resume", "--no-progress",
                    *rest])  # fmt: skip
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err
    for path, data in before.items():
        assert path.read_bytes() == data  # config.yaml and status.json untouched


def test_resuming_a_finished_run_is_nothing_to_do(finished_run, capsys):
    before = (finished_run / "status.json").read_bytes()
    assert train_main(["--algo", "ppo", "--out", str(finished_run), "--resume",
                       "--no-progress"]) == 0  # fmt: skip
    assert "nothing to do" in capsys.readouterr().err
    assert (finished_run / "status.json").read_bytes() == before


def test_resume_at_the_last_step_writes_the_final_model(tmp_path):
    # cut after the last checkpoint, before the final model: --resume finishes the run
    run = tmp_path / "run"
    assert train_main(_tiny(run)) == 0
    last = json.loads((run / "status.json").read_text())["game_steps"]
    assert (run / "checkpoints" / f"step_{last:012d}.zip").exists() and last >= 400
    for name in ("final_model.zip", "final_model.meta.json"):
        (run / name).unlink()
    (run / "status.json").write_text(json.dumps({"state": "running", "game_steps": last}))
    assert train_main(["--algo", "ppo", "--out", str(run), "--resume", "--no-progress"]) == 0
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "finished" and status["game_steps"] == last
    assert (run / "final_model.zip").exists()


def test_resume_continues_to_the_saved_length_and_purges_later_events(tmp_path):
    # rollouts of 16 steps x 4 games = 64 game steps; a run killed after its checkpoint at 256
    # game steps (the first rollout end after 200) had logged up to 448: the resume drops those
    # later events, so the curves do not overlap, and trains exactly the 448 game steps that
    # --steps 400 gives an uninterrupted run
    run = tmp_path / "run"
    assert train_main(_tiny(run)) == 0
    assert [s for s, _ in _scalars(run)["train/shaping_on"]] == list(range(64, 448 + 1, 64))
    for p in (run / "checkpoints").iterdir():
        if not p.name.startswith("step_000000000256"):
            p.unlink()
    for name in ("final_model.zip", "final_model.meta.json"):
        (run / name).unlink()
    (run / "status.json").write_text(json.dumps({"state": "running", "game_steps": 448}))
    assert train_main(["--algo", "ppo", "--out", str(run), "--resume", "--no-progress"]) == 0
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "finished" and status["game_steps"] == 448
    # each rollout end logged once, in order: the purged 320 to 448 logged again by the resume
    assert [s for s, _ in _scalars(run)["train/shaping_on"]] == list(range(64, 448 + 1, 64))
    assert [s for s, _ in _scalars(run)["eval/V_mean"]] == [256, 448]


def test_horizon_factor_is_honoured(tmp_path):
    run = tmp_path / "run"
    assert train_main(_tiny(run, "horizon_factor=1.5", "eval.n_states=0", steps=64)) == 0
    meta = json.loads((run / "final_model.meta.json").read_text())
    assert meta["horizon_factor"] == 1.5 and meta["game"]["horizon_factor"] == 1.5
