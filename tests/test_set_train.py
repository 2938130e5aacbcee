"""The set trainer: stages cycling K, one actor across them, run folder, per-K TensorBoard, and
--resume across stages (tiny runs; counts worked out from the settings)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("torch")
pytest.importorskip("tensorboard")

from relay_gym.evaluation.set_models import load_set_policy  # noqa: E402
from relay_gym.training.set_train import main  # noqa: E402

# 4 games x 4 steps = 16 game steps per iteration; 16 per stage: one iteration per stage
TINY = ["--set", "n_games=4", "n_steps=4", "minibatches=2", "epochs=1", "hidden=8", "embed=8",
        "eval_states=4", "eval_agents=[4]"]  # fmt: skip


def _run(out, steps: int, *extra: str) -> int:
    argv = ["--agents", "1", "2", "--steps", str(steps), "--stage-steps", "16", "--out", str(out)]
    return main([*argv, *extra, *TINY])


def test_stages_cycle_k_and_resume_continues(tmp_path) -> None:
    out = tmp_path / "run"
    assert _run(out, 32) == 0  # stages 0 (K=1) and 1 (K=2)
    meta = json.loads((out / "final_model.set.meta.json").read_text())
    assert meta["n_agents_seen"] == [1, 2] and meta["frames_per_k"] == {"1": 16, "2": 16}
    assert meta["team_size_invariant"] is True
    # a used folder is refused without --resume
    with pytest.raises(SystemExit) as exc:
        _run(out, 64)
    assert exc.value.code == 2
    # --resume to 64 game steps: stages 2 (K=1) and 3 (K=2) follow
    assert _run(out, 64, "--resume") == 0
    meta = json.loads((out / "final_model.set.meta.json").read_text())
    assert meta["frames_per_k"] == {"1": 32, "2": 32}
    assert meta["extra"]["game_steps"] == 64
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "finished" and status["stage"] == 4
    ckpts = sorted(p.name for p in (out / "checkpoints").glob("checkpoint_*.pt"))
    assert ckpts == [f"checkpoint_{n:012d}.pt" for n in (16, 32, 48, 64)]
    assert {p.name for p in (out / "tb").iterdir()} == {"K_1", "K_2", "K_4", "all"}
    assert (out / "best_model.set.pt").exists()
    # the one model plays a K it never saw
    from relay_gym.core.config import RelayConfig

    policy = load_set_policy(out, RelayConfig(n_agents=6))
    assert policy.meta["n_agents_seen"] == [1, 2]


def test_bad_settings_exit_2(tmp_path) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--agents", "0", "--steps", "10", "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        main(["--agents", "3", "--steps", "10", "--out", str(tmp_path / "x"), "--set", "nope=1"])
    assert exc.value.code == 2


def test_relay_train_adapter(tmp_path) -> None:

    from relay_gym.training.set_train import check, settings_from_run, train
    from relay_gym.training.settings import RunSettings

    hp = {"stage_agents": [2, 1], "stage_steps": 16, "n_steps": 4, "minibatches": 2,
          "epochs": 1, "hidden": 8, "embed": 8}  # fmt: skip
    rs = RunSettings.from_dict({"algo": "set-ppo", "agents": 2, "steps": 32, "n_games": 4,
                                "seed": 3, "hyperparams": hp,
                                "eval": {"n_states": 4, "seed": 9}})  # fmt: skip
    s = settings_from_run(rs)
    assert (s.agents, s.steps, s.n_games, s.seed, s.stage_steps) == ([2, 1], 32, 4, 3, 16)
    assert (s.eval_states, s.heldout_seed) == (4, 9)  # relay-train's eval.n_states, eval.seed
    with pytest.raises(ValueError, match=r"hyperparams.eval_states: set by relay-train's eval"):
        check(rs.replace(hyperparams={**hp, "eval_states": 4}))
    with pytest.raises(ValueError, match="unknown keys"):
        check(rs.replace(hyperparams={"nope": 1}))
    warm = {"expert": "planner", "n_states": 5}
    cont = settings_from_run(rs.replace(action_type="continuous", warm_start=warm))
    assert cont.action_type == "continuous"
    assert (cont.warm_start["expert"], cont.warm_start["n_states"]) == ("planner", 5)
    with pytest.raises(ValueError, match="warm_start.expert"):
        check(rs.replace(warm_start={"expert": "oracle"}))
    assert train  # relay-train's trainer, called below through the framework registry


def test_relay_train_and_relay_eval_through_the_registries(tmp_path) -> None:
    from relay_gym.evaluation.cli import main as eval_main
    from relay_gym.evaluation.results import read_results
    from relay_gym.training.cli import main as train_main

    run = tmp_path / "r"
    hp = ["hyperparams.stage_agents=[2,1]", "hyperparams.stage_steps=16", "hyperparams.n_steps=4",
          "hyperparams.minibatches=2", "hyperparams.epochs=1", "hyperparams.hidden=8",
          "hyperparams.embed=8", "eval.n_states=4", "warm_start=null"]  # fmt: skip
    argv = ["--algo", "set-mappo", "--scenario", "iso", "--agents", "2", "--steps", "32",
            "--out", str(run), "--no-progress", "--set", "n_games=4", *hp]  # fmt: skip
    assert train_main(argv) == 0
    meta = json.loads((run / "final_model.set.meta.json").read_text())
    assert meta["frames_per_k"] == {"1": 16, "2": 16}
    assert (run / "set_config.yaml").exists() and (run / "config.yaml").exists()
    out = tmp_path / "eval"
    argv = ["--policy", str(run), "--agents", "3", "6", "--scenario", "iso", "--n-states", "2",
            "--out", str(out), "--no-progress"]  # fmt: skip
    assert eval_main(argv) == 0
    res = read_results(out / "results.csv")
    mine = res["policy"] == str(run)
    assert sorted(set(res["K"][mine].tolist())) == [3, 6] and mine.sum() == 4
