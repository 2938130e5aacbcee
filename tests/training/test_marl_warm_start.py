"""The warm start of BenchMARL's MAPPO and IPPO (relay_gym.training.marl over
relay_gym.training.warm_start, and relay-train): the expert's episodes as demonstrations, the fit
of actor, scale and critic to given targets, and the run that starts from it (frame-0 evaluation
and checkpoint, no second imitation on resume)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("benchmarl")
torch = pytest.importorskip("torch")

from relay_gym.baseline import BaselinePolicy  # noqa: E402
from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.core.initial_states import sample_initial_states  # noqa: E402
from relay_gym.core.observations import global_state_size, observation_size  # noqa: E402
from relay_gym.core.rollout import rollout  # noqa: E402
from relay_gym.envs.torchrl_env import GROUP  # noqa: E402
from relay_gym.training import cli as train_cli  # noqa: E402
from relay_gym.training import marl  # noqa: E402
from relay_gym.training.settings import RunSettings  # noqa: E402
from relay_gym.training.warm_start import (  # noqa: E402
    WARM_START_SEED_OFFSET,
    Demonstrations,
    demonstrations,
    fit,
)
from tests.conftest import MARL_TINY as TINY  # noqa: E402
from tests.conftest import read_scalars  # noqa: E402


def test_demonstrations_are_the_experts_episodes_with_their_returns() -> None:
    cfg = RelayConfig(n_agents=2, horizon_factor=1.0)
    demos = demonstrations(cfg, 6, 11, "baseline", marl.demonstration_inputs("local"),
                           "continuous")  # fmt: skip
    states = sample_initial_states(cfg, 6, np.random.default_rng(11))
    played = rollout(BaselinePolicy(cfg), cfg, states)
    # one row per (game, step) of the 6 episodes; the observation and state widths of SPEC.md's
    # local view and global state at K = 2
    assert len(demos) == int(played["T_del"].sum())
    assert demos.inputs["obs"].shape == (len(demos), 2, observation_size(cfg, "local"))
    assert demos.inputs["state"].shape == (len(demos), global_state_size(cfg))
    assert demos.actions.shape == (len(demos), 2, 2)
    assert float(demos.actions.abs().max()) <= 1.0
    # the first 6 rows are the games' first steps, whose return to go is the discounted return
    # of the whole episode: SPEC.md's V
    np.testing.assert_allclose(demos.returns[:6].numpy(), played["V"], rtol=1e-5, atol=1e-5)


def _tiny_experiment(tmp_path: Path, algo: str) -> object:
    settings = RunSettings.from_dict({
        "algo": algo, "scenario": "iso", "agents": 2, "steps": 800, "n_games": 4,
        "action_type": "continuous", "observation": "local",
        "hyperparams": {"frames_per_batch": 400, "model": {"num_cells": [32, 32]}},
    })  # fmt: skip
    parts = marl.experiment_parts(settings, tmp_path / algo)
    return marl.RunExperiment(**parts, callbacks=[], run_dir=tmp_path / algo,
                              on_checkpoint=lambda e: None)  # fmt: skip


@pytest.mark.parametrize("algo", ["mappo", "ippo"])
def test_the_fit_reaches_given_actions_scale_and_values(tmp_path, algo) -> None:
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    torch.manual_seed(0)
    exp = _tiny_experiment(tmp_path, algo)
    cfg = RelayConfig(n_agents=2)
    n = 512
    gen = torch.Generator().manual_seed(1)
    obs = torch.rand(n, 2, observation_size(cfg, "local"), generator=gen)
    state = torch.rand(n, global_state_size(cfg), generator=gen)
    target = torch.tensor([0.6, -0.3])
    demos = Demonstrations({"obs": obs, "state": state}, target.expand(n, 2, 2).clone(),
                           torch.full((n,), 1.25))  # fmt: skip
    module = exp.losses[GROUP]
    params = [p for p in (*module.actor_network.parameters(),
                          *module.critic_network.parameters()) if p.requires_grad]  # fmt: skip
    history = fit([demos], marl.imitation_loss(module, GROUP, -1.0), params, epochs=150,
                  batch_size=128, learning_rate=3e-3, seed=0)  # fmt: skip
    assert len(history) == 150 and history[-1]["actor"] < history[0]["actor"]
    assert set(history[0]) == {"actor", "scale", "critic"}
    # the policy BenchMARL collects with (the loss's own actor, same weights) now acts as the
    # targets say: deterministic action (0.6, -0.3), TanhNormal scale exp(-1), value 1.25
    td = _whole(demos)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        out = exp.group_policies[GROUP](td.clone())
        value = exp.losses[GROUP].critic_network(td.clone()).get((GROUP, "state_value"))
    action = out.get((GROUP, "action")).numpy()
    np.testing.assert_allclose(action, np.broadcast_to(target.numpy(), action.shape), atol=0.05)
    np.testing.assert_allclose(out.get((GROUP, "scale")).numpy(), math.exp(-1.0), atol=0.03)
    np.testing.assert_allclose(value.numpy(), 1.25, atol=0.05)


def _whole(demos: Demonstrations):
    """Every row of ``demos`` as the TensorDict the BenchMARL modules read."""
    from tensordict import TensorDict

    obs = demos.inputs["obs"]
    agents = TensorDict({"observation": obs}, batch_size=obs.shape[:2])
    return TensorDict({GROUP: agents, "state": demos.inputs["state"]}, batch_size=obs.shape[:1])


def test_a_run_starts_from_the_imitated_actor_and_resumes_without_imitating_again(
        tmp_path, capsys) -> None:  # fmt: skip
    out = tmp_path / "run"
    argv = ["--algo", "mappo", "--scenario", "iso", "--agents", "2", "--seed", "4", "--out",
            str(out), "--no-progress", "--steps", "400", "--set", *TINY,
            "action_type=continuous", "aids=null",
            "warm_start={expert: baseline, n_states: 5, epochs: 2, batch_size: 64}"]  # fmt: skip
    assert train_cli.main(argv) == 0
    # the baseline's 5 training episodes (C_time = 1) of seed 4 + the offset: sum of T_del rows
    cfg = RelayConfig(n_agents=2, horizon_factor=1.0)
    rng = np.random.default_rng(4 + WARM_START_SEED_OFFSET)
    rows = int(rollout(BaselinePolicy(cfg), cfg, sample_initial_states(cfg, 5, rng))["T_del"].sum())
    assert f"warm start on {rows:,} baseline rows (5 states, 2 epochs)" in capsys.readouterr().err
    assert (out / "checkpoints" / "checkpoint_000000000000.pt").exists()
    scalars = read_scalars(out)
    assert [step for step, _ in scalars["eval/V_mean"]] == [0, 400]
    assert [step for step, _ in scalars["warm_start/actor_loss"]] == [0, 1]
    argv[argv.index("--steps") + 1] = "800"
    assert train_cli.main([*argv, "--resume"]) == 0
    assert "warm start on" not in capsys.readouterr().err
    assert [step for step, _ in read_scalars(out)["eval/V_mean"]] == [0, 400, 800]


def test_a_stop_during_the_imitation_keeps_its_checkpoint(tmp_path, monkeypatch) -> None:
    from relay_gym.training import signals

    # a stop request (what SIGINT / SIGTERM set) already at the start: the imitation finishes,
    # is checkpointed at frame 0, and the run ends "interrupted" before its first batch
    monkeypatch.setattr(signals.GracefulStop, "requested", property(lambda self: True))
    out = tmp_path / "run"
    argv = ["--algo", "mappo", "--scenario", "iso", "--agents", "2", "--seed", "0", "--out",
            str(out), "--no-progress", "--steps", "400", "--set", *TINY, "action_type=continuous",
            "warm_start={expert: baseline, n_states: 5, epochs: 1, batch_size: 64}"]  # fmt: skip
    assert train_cli.main(argv) == 130
    assert json.loads((out / "status.json").read_text())["state"] == "interrupted"
    assert (out / "checkpoints" / "checkpoint_000000000000.pt").exists()
    monkeypatch.undo()
    assert train_cli.main([*argv, "--resume"]) == 0
    assert json.loads((out / "status.json").read_text())["game_steps"] == 400


@pytest.mark.parametrize("args,message", [
    (["--algo", "mappo", "--action-type", "discrete"], "mappo with discrete actions cannot"),
    (["--algo", "maddpg"], "maddpg takes no warm start"),
])  # fmt: skip
def test_warm_start_is_refused_where_it_does_not_apply(tmp_path, capsys, args, message) -> None:
    argv = [*args, "--scenario", "iso", "--agents", "2", "--seed", "0", "--steps", "400",
            "--out", str(tmp_path / "a"), "--no-progress", "--set", "warm_start=true"]  # fmt: skip
    with pytest.raises(SystemExit) as exc:
        train_cli.main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "a").exists()
