"""relay-train's warm start: a new PPO model imitates the baseline before RL
(relay_gym.training.sb3_train.warm_start)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from relay_gym.baseline import BaselinePolicy  # noqa: E402
from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.core.initial_states import sample_initial_states  # noqa: E402
from relay_gym.core.rollout import rollout  # noqa: E402
from relay_gym.training.cli import main as train_main  # noqa: E402
from relay_gym.training.warm_start import WARM_START_SEED_OFFSET  # noqa: E402


def _tiny_warm_ppo(run, eval_states: int) -> list[str]:  # noqa: ANN001 - a Path
    """PPO at K = 2, seed 3, 64 game steps in rollouts of 8 steps of 4 games, warm-started from
    the baseline's episodes of 5 states in 2 epochs."""
    return ["--algo", "ppo", "--scenario", "iso", "--agents", "2", "--steps", "64",
            "--seed", "3", "--out", str(run), "--no-progress", "--set", "n_games=4",
            f"eval.n_states={eval_states}", "hyperparams.n_steps=8", "hyperparams.batch_size=32",
            "warm_start={expert: baseline, n_states: 5, epochs: 2}"]  # fmt: skip


def test_warm_start_uses_the_baseline_episodes_of_its_own_seed(tmp_path, capsys) -> None:
    run = tmp_path / "run"
    assert train_main(_tiny_warm_ppo(run, eval_states=0)) == 0
    settings = yaml.safe_load((run / "config.yaml").read_text())["settings"]
    # the given fields over the defaults table's ppo entry (expert planner, 4,000 states,
    # 10 epochs; its other fields are settings.WarmStartSettings' documented defaults)
    assert settings["warm_start"] == {"expert": "baseline", "n_states": 5, "epochs": 2,
                                      "batch_size": 4096, "learning_rate": 0.001,
                                      "log_std": -1.0}  # fmt: skip
    # the demonstrations are the baseline's 5 training episodes (C_time = 1) of seed 3 + offset:
    # one row per drone and step, K * sum of T_del
    cfg = RelayConfig(n_agents=2, horizon_factor=1.0)
    rng = np.random.default_rng(3 + WARM_START_SEED_OFFSET)
    played = rollout(BaselinePolicy(cfg), cfg, sample_initial_states(cfg, 5, rng))
    rows = 2 * int(played["T_del"].sum())
    assert f"warm start on {rows:,} baseline rows (5 states, 2 epochs)" in capsys.readouterr().err


def test_warm_start_is_refused_where_it_does_not_apply(tmp_path, capsys) -> None:
    args = ["--algo", "ppo", "--view", "game", "--scenario", "iso", "--agents", "2", "--steps",
            "64", "--seed", "0", "--out", str(tmp_path / "r"), "--no-progress", "--set",
            "warm_start={n_states: 5}", "eval.n_states=0"]  # fmt: skip
    with pytest.raises(SystemExit) as exc:
        train_main(args)
    assert exc.value.code == 2
    assert "warm_start: only on the slot view" in capsys.readouterr().err


def test_sac_warm_start_regresses_the_actor_onto_the_expert(tmp_path, capsys) -> None:
    from relay_gym.models.sb3 import load_sb3_policy

    run = tmp_path / "sac"
    args = ["--algo", "sac", "--scenario", "iso", "--agents", "1", "--steps", "40", "--seed",
            "0", "--out", str(run), "--no-progress", "--set", "n_games=2", "eval.n_states=0",
            "hyperparams.learning_starts=1000", "hyperparams.buffer_size=1000",
            "hyperparams.policy_kwargs={net_arch: [32, 32]}",
            "warm_start={n_states: 40, epochs: 60, batch_size: 256}"]  # fmt: skip
    assert train_main(args) == 0  # learning_starts > steps: the model is the warm start alone
    cfg = RelayConfig(n_agents=1, horizon_factor=1.5)
    states = sample_initial_states(cfg, 50, np.random.default_rng(123))
    learned = rollout(load_sb3_policy(run / "final_model.zip", cfg), cfg, states)
    # an untrained actor's mean action is about 0 (it barely moves, it cannot deliver); the
    # actor regressed onto the baseline's actions delivers in most states
    assert learned["success"].mean() > 0.5


def test_an_sb3_warm_start_is_evaluated_at_step_0_and_recorded(tmp_path) -> None:
    import json

    from tests.conftest import read_scalars

    run = tmp_path / "run"
    assert train_main(_tiny_warm_ppo(run, eval_states=4)) == 0
    # one rollout is 8 steps of 4 games = 32 game steps: --steps 64 is two; the evaluation at
    # game step 0 plays the imitated model before any update, the last one the final model
    assert [s for s, _ in read_scalars(run)["eval/V_mean"]] == [0, 64]
    status = json.loads((run / "status.json").read_text())
    record = status["warm_start"]
    assert (record["expert"], record["n_states"], record["epochs"]) == ("baseline", 5, 2)
    assert set(record["step_0"]) == {"success_rate", "V_mean", "V_over_baseline"}
    assert (run / "checkpoints" / "step_000000000000.zip").exists()
    final = json.loads((run / "final_model.meta.json").read_text())
    assert final["extra"]["warm_start"] == record
    assert yaml.safe_load((run / "config.yaml").read_text())["warm_start"] == record
