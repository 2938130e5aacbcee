"""relay_gym.training.marl through relay-train: two-iteration MAPPO and MADDPG runs whose
exported actors play through relay-eval, the run folder and its TensorBoard scalars, stop and
resume (falling back from a broken checkpoint, later events purged), the settings that reach
BenchMARL (gamma, typed values), the BenchMARL task and its logged metrics, and the Hydra
route's config."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

pytest.importorskip("benchmarl")
torch = pytest.importorskip("torch")

from relay_gym.core.budget import BUDGET_TABLE  # noqa: E402
from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.core.initial_states import InitialStates  # noqa: E402
from relay_gym.evaluation import cli as eval_cli  # noqa: E402
from relay_gym.evaluation.entry_points import policy_kind, resolve_policy  # noqa: E402
from relay_gym.training import cli as train_cli  # noqa: E402
from relay_gym.training import signals  # noqa: E402
from relay_gym.training.benchmarl_task import RelayTask, RelayTaskClass  # noqa: E402
from tests.conftest import MARL_OFF_POLICY as OFF_POLICY  # noqa: E402
from tests.conftest import MARL_TINY as TINY  # noqa: E402
from tests.conftest import read_scalars  # noqa: E402
from tests.helpers import table_budget_by_hand  # noqa: E402


def _train(tmp_path, name, *args):
    out = tmp_path / name
    argv = ["--scenario", "iso", "--agents", "3", "--seed", "1", "--out", str(out),
            "--no-progress", *args]  # fmt: skip
    return out, train_cli.main(argv)


def _scalars(tb_dir):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(tb_dir))
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def _eval(tmp_path, policy, *extra):
    out = tmp_path / ("eval_" + str(abs(hash((policy, extra)))))
    argv = ["--policy", policy, "--scenario", "iso", "--agents", "3", "--n-states", "12",
            "--out", str(out), "--workers", "1", *extra]  # fmt: skip
    assert eval_cli.main(argv) == 0
    with open(out / "results.csv") as f:
        return list(csv.DictReader(f))


def test_mappo_two_iterations_run_folder_tensorboard_and_relay_eval(tmp_path):
    # the entropy coefficient 0.2 halved after each of the two collected batches of 400 frames
    decay = ["hyperparams.algorithm.entropy_coef=0.2", "hyperparams.algorithm.entropy_decay=0.5"]
    # --defaults base: the discrete, from-scratch MAPPO (the table's tuned entry warm-starts)
    out, status = _train(tmp_path, "mappo", "--algo", "mappo", "--defaults", "base", "--steps",
                         "800", "--set", *TINY, *decay)  # fmt: skip
    assert status == 0
    for name in ("config.yaml", "final_model.pt", "final_model.meta.json", "best_model.pt",
                 "checkpoints/checkpoint_000000000800.pt",
                 "checkpoints/step_000000000400.pt"):  # fmt: skip
        assert (out / name).exists(), name
    status = json.loads((out / "status.json").read_text())
    assert (status["state"], status["game_steps"]) == ("finished", 800)
    best = json.loads((out / "best_model.meta.json").read_text())["extra"]["eval"]["V_mean"]
    assert status["best_eval_V"] == best
    meta = json.loads((out / "final_model.meta.json").read_text())
    # local view of K = 3, isotropic, jammer-free: 4 + 1 + 2 * 3 = 11 entries
    assert (meta["algorithm"], meta["observation"], meta["action_type"]) == (
        "mappo", "local", "discrete")  # fmt: skip
    assert meta["obs_dim"] == 11 and meta["extra"]["game_steps"] == 800
    scalars = _scalars(out / "tb")
    for tag in ("rollout/success_rate", "rollout/V_mean", "rollout/T_del_mean",
                "rollout/D_tot_mean", "eval/success_rate", "eval/V_mean",
                "eval/V_over_baseline", "train/shaping_on", "time/fps"):  # fmt: skip
        assert tag in scalars, tag
    assert [s for s, _ in scalars["eval/V_mean"]] == [400, 800]  # every 400 frames
    assert scalars["train/entropy_coef"] == [(400, pytest.approx(0.1)), (800, pytest.approx(0.05))]
    # the actor's diagnostics beside the evaluation: P(stay) is a probability, and the entropy
    # of a distribution over the 9 isotropic actions is at most ln 9 = 2.197
    assert [s for s, _ in scalars["actor/p_stay_mean"]] == [400, 800]
    assert all(0.0 <= v <= 1.0 for _, v in scalars["actor/p_stay_mean"])
    assert all(0.0 <= v <= np.log(9) + 1e-6 for _, v in scalars["actor/entropy"])
    # success rate is a rate, T_del at most T_max of the training horizon (C_time = 1)
    t_max = RelayConfig(n_agents=3, horizon_factor=1.0).max_steps
    assert all(0.0 <= v <= 1.0 for _, v in scalars["rollout/success_rate"])
    assert all(0 < v <= t_max for _, v in scalars["rollout/T_del_mean"])
    # relay-eval plays the run folder, paired with the baseline on the same 12 states
    assert policy_kind(str(out)) == "torch model"
    rows = _eval(tmp_path, str(out))
    labels = {r["policy"] for r in rows}
    assert len(rows) == 24 and "baseline" in labels and len(labels) == 2


def test_maddpg_two_iterations_paper_observation_and_stochastic_eval(tmp_path):
    out, status = _train(tmp_path, "maddpg", "--algo", "maddpg", "--steps", "800",
                         "--set", *TINY, *OFF_POLICY)  # fmt: skip
    assert status == 0
    meta = json.loads((out / "final_model.meta.json").read_text())
    # the paper's MADDPG view of K = 3: 2 (K + 1) offsets + K flags = 11; continuous actions
    assert (meta["observation"], meta["action_type"], meta["obs_dim"]) == (
        "maddpg",
        "continuous",
        11,
    )
    model = str(out / "final_model.pt")
    config = RelayConfig(n_agents=3)
    det = resolve_policy(model, config)
    from relay_gym.core.engine import RelayEngine
    from relay_gym.core.initial_states import sample_initial_states

    engine = RelayEngine(config, 5)
    engine.reset(sample_initial_states(config, 5, np.random.default_rng(0)))
    a1, a2 = det.act_batch(engine), det.act_batch(engine)
    assert a1.shape == (5, 3, 2) and np.all(np.abs(a1) <= 1.0)
    np.testing.assert_array_equal(a1, a2)  # deterministic by default
    s1 = resolve_policy(model, config, seed=3, deterministic=False).act_batch(engine)
    s2 = resolve_policy(model, config, seed=3, deterministic=False).act_batch(engine)
    np.testing.assert_array_equal(s1, s2)  # seeded sampling
    assert not np.allclose(s1, a1)  # exploration noise on
    rows = _eval(tmp_path, model, "--stochastic", "--no-baseline")
    assert len(rows) == 12
    with pytest.raises(ValueError, match="K=3"):
        resolve_policy(model, RelayConfig(n_agents=4))


def test_stop_writes_a_checkpoint_and_resume_continues(tmp_path, monkeypatch):
    # a stop request (what SIGINT / SIGTERM set) ends the run after its first iteration
    monkeypatch.setattr(signals.GracefulStop, "requested", property(lambda self: True))
    aids = ["aids.bonus={share: 0.5}", "aids.curriculum={share: 1.0}"]
    out, status = _train(tmp_path, "ippo", "--algo", "ippo", "--defaults", "base", "--steps",
                         "800", "--set", *TINY, *aids)  # fmt: skip
    assert status == 130
    assert json.loads((out / "status.json").read_text())["state"] == "interrupted"
    assert (out / "checkpoints" / "checkpoint_000000000400.pt").exists()
    assert not (out / "final_model.pt").exists()
    monkeypatch.undo()
    with pytest.raises(SystemExit):  # a started run is not overwritten without --resume
        _train(tmp_path, "ippo", "--algo", "ippo", "--defaults", "base", "--steps", "800",
               "--set", *TINY)  # fmt: skip
    _, status = _train(tmp_path, "ippo", "--algo", "ippo", "--steps", "800", "--resume")
    assert status == 0
    status = json.loads((out / "status.json").read_text())
    assert (status["state"], status["game_steps"]) == ("finished", 800)
    scalars = _scalars(out / "tb")
    assert [s for s, _ in scalars["eval/V_mean"]] == [400, 800]  # one TensorBoard run, continued
    # the schedules continue: batch 1 collected at progress 0, batch 2 (after the resume) at
    # 400 / 800 = 0.5, where the bonus (share 0.5) is off and the curriculum (share 1) half-way
    assert scalars["train/shaping_on"] == [(400, 1.0), (800, 0.0)]
    assert scalars["train/curriculum_progress"] == [(400, 0.0), (800, 0.5)]
    state = torch.load(out / "checkpoints" / "checkpoint_000000000800.pt", weights_only=False)
    assert state["state"]["total_frames"] == 800 and state["state"]["n_iters_performed"] == 2


def test_task_configs_log_info_and_bad_values():
    for task in RelayTask:
        t = task.get_from_yaml()
        assert isinstance(t, RelayTaskClass) and t.config["n_agents"] == 3
    t = RelayTask.DIR_JAM.get_task(config={"n_agents": 5, "observation": "maddpg"})
    env = t.get_env_fun(num_envs=4, continuous_actions=True, seed=0, device="cpu")()
    assert t.group_map(env) == {"agents": [f"drone_{k}" for k in range(5)]}
    # MADDPG view, dir-jam, K = 5: 2 * 6 + 5 + 4 + 2 * 5 = 31
    assert t.observation_spec(env)["agents", "observation"].shape == (5, 31)
    assert t.state_spec(env)["state"].shape == (1 + 5 * 5 + 4,)
    assert (
        t.max_steps(env)
        == RelayConfig.for_scenario("dir-jam", n_agents=5, horizon_factor=1.0).max_steps
    )
    # the hand-worked K = 1 game (tests/envs/test_torchrl_env.py): standing still delivers at t = 2,
    # so every episode has success 1, T_del 2, D_tot 0 and V = gamma^2 budget(1.8; 1)
    one = RelayTask.ISO.get_task(config={"n_agents": 1})
    env = one.get_env_fun(num_envs=2, continuous_actions=False, seed=0, device="cpu")()
    states = InitialStates(np.array([1.8]), np.array([[[0.9, 0.0]]]), np.zeros((1, 1)),
                           np.array([[0.9, 1e6]]), np.zeros((1, 2)))  # fmt: skip
    env.initial_states_fn = lambda index: InitialStates.concatenate([states] * len(index))

    def stay(td):
        td["agents", "action"] = torch.zeros(2, 1, dtype=torch.int64)
        return td

    logged = RelayTaskClass.log_info(env.rollout(6, policy=stay, break_when_any_done=False))
    budget = table_budget_by_hand(1.8, *BUDGET_TABLE[1])
    assert logged["collection/relay/success_rate"] == 1.0
    assert logged["collection/relay/T_del_mean"] == 2.0
    assert logged["collection/relay/D_tot_mean"] == 0.0
    assert logged["collection/relay/V_mean"] == pytest.approx(0.99**2 * budget, rel=1e-6)
    with pytest.raises(ValueError, match="unknown keys"):
        RelayTask.ISO.get_task(config={"n_drones": 3}).get_env_fun(2, True, 0, "cpu")
    with pytest.raises(ValueError, match="scenario"):
        RelayTask.ISO.get_task(config={"scenario": "dir"}).get_env_fun(2, True, 0, "cpu")


@pytest.mark.parametrize("args,message", [
    (["--algo", "maddpg", "--action-type", "discrete"], "maddpg needs continuous"),
    (["--algo", "mappo", "--set", "observation=global"], "observation: got 'global'"),
    (["--algo", "mappo", "--set", "hyperparams.experiment.lr=abc"], "expected a number"),
    (["--algo", "mappo", "--set", "hyperparams.experiment.max_n_frames=5"], "set by relay-train"),
    (["--algo", "mappo", "--set", "hyperparams.algorithm.entropy_cof=0.1"], "entropy_cof"),
    (["--algo", "mappo", "--set", "hyperparams.model.num_cells=[0]"], "positive integers"),
    (["--algo", "ippo", "--action-type", "discrete", "--set", "warm_start=true"],
     "ippo with discrete actions cannot"),
    (["--algo", "maddpg", "--set", "hyperparams.algorithm.entropy_decay=0.9"], "no entropy"),
    (["--algo", "mappo", "--set", "hyperparams.algorithm.entropy_decay=1.5"], "entropy_decay"),
])  # fmt: skip
def test_bad_marl_arguments_are_refused_before_the_folder(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        _train(tmp_path, "a", *args, "--steps", "400")
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "a").exists()


def test_gamma_and_exponents_reach_benchmarl(tmp_path) -> None:
    from relay_gym.training.loader import TrainArgs, resolve_settings
    from relay_gym.training.marl_config import experiment_config

    default = resolve_settings(TrainArgs(algo="mappo"))
    assert experiment_config(default, tmp_path).gamma == 0.99  # the shipped default
    s = resolve_settings(TrainArgs(algo="mappo", overrides=[
        "hyperparams.experiment.gamma=0.9", "hyperparams.experiment.lr=1e-4"]))  # fmt: skip
    cfg = experiment_config(s, tmp_path)
    assert cfg.gamma == 0.9 and cfg.lr == 1e-4 and isinstance(cfg.lr, float)


def test_resume_skips_a_broken_checkpoint_and_purges_later_events(tmp_path, capsys):
    # the entropy coefficient 0.2 halved after each of the two collected batches of 400 frames
    decay = ["hyperparams.algorithm.entropy_coef=0.2", "hyperparams.algorithm.entropy_decay=0.5"]
    # --defaults base: the discrete, from-scratch MAPPO (the table's tuned entry warm-starts)
    out, status = _train(tmp_path, "mappo", "--algo", "mappo", "--defaults", "base", "--steps",
                         "800", "--set", *TINY, *decay)  # fmt: skip
    assert status == 0
    ckpt = out / "checkpoints"
    names = sorted(p.name for p in ckpt.glob("checkpoint_*.pt"))
    assert names == ["checkpoint_000000000400.pt", "checkpoint_000000000800.pt"]
    broken = ckpt / "checkpoint_000000000800.pt"
    data = broken.read_bytes()
    broken.write_bytes(data[: len(data) // 2])  # cut off by a full disk
    (out / "final_model.pt").unlink()
    (out / "status.json").write_text(json.dumps({"state": "running", "game_steps": 800}))
    capsys.readouterr()
    _, status = _train(tmp_path, "mappo", "--algo", "mappo", "--resume")
    assert status == 0
    err = capsys.readouterr().err
    assert (
        "skipped checkpoint checkpoint_000000000800.pt" in err
        and "from checkpoint_000000000400.pt" in err
    )
    assert json.loads((out / "status.json").read_text())["state"] == "finished"
    scalars = read_scalars(out)  # each event file on its own: purged from the files
    # the first part's evaluation at 800 was purged; the resumed part logged its own
    assert [s for s, _ in scalars["eval/V_mean"]] == [400, 800]
    assert [s for s, _ in scalars["time/fps"]] == [400, 800]


def test_hydra_route_composes_the_shipped_config():
    from hydra import compose, initialize_config_module

    with initialize_config_module(config_module="relay_gym.training.conf", version_base=None):
        cfg = compose(config_name="config", overrides=["algorithm=mappo", "task=relay/iso_jam",
                                                       "task.n_agents=4"])  # fmt: skip
    assert cfg.task.scenario == "iso-jam" and cfg.task.n_agents == 4
    assert cfg.algorithm.clip_epsilon == 0.2  # BenchMARL's own MAPPO config, from its package
    from benchmarl.hydra_config import load_task_config_from_hydra

    task = load_task_config_from_hydra(cfg.task, "relay/iso_jam")
    assert isinstance(task, RelayTaskClass) and task.config["n_agents"] == 4


def test_masac_discrete_one_iteration_plays_through_the_resolver(tmp_path):
    out, status = _train(tmp_path, "masac", "--algo", "masac", "--action-type", "discrete",
                         "--steps", "400", "--set", *TINY, *OFF_POLICY)  # fmt: skip
    assert status == 0
    policy = resolve_policy(str(out), RelayConfig(n_agents=3))
    from relay_gym.core.initial_states import sample_initial_states
    from relay_gym.core.rollout import rollout

    config = RelayConfig(n_agents=3)
    m = rollout(policy, config, sample_initial_states(config, 4, np.random.default_rng(1)))
    assert policy.action_type == "discrete" and m["V"].shape == (4,)
    assert np.all(m["T_del"] <= config.max_steps)


def test_no_progress_output_has_no_warnings_or_colour_codes(tmp_path, capfd):
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # --steps 500 in batches of 400: trained as 800, which relay-train says in game steps
        _, status = _train(tmp_path, "quiet", "--algo", "mappo", "--defaults", "base",
                           "--steps", "500", "--set", *TINY, "eval.n_states=2")  # fmt: skip
    assert status == 0
    assert not [w for w in caught if "SyncDataCollector" in str(w.message)]
    err = capfd.readouterr().err
    assert "\x1b[" not in err and "[torchrl][INFO]" not in err and "Warning" not in err
    assert "--steps 500 is trained as 800 game steps" in err and "frames" not in err
