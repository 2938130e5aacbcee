"""Continuous set actors and the set trainer's warm start (relay_gym.training.set_train over
relay_gym.training.warm_start): the Gaussian head by hand, the expert's episodes as
demonstrations, the fit, and relay-train's ``--agents`` list."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from relay_gym.baseline import BaselinePolicy  # noqa: E402
from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.core.engine import RelayEngine  # noqa: E402
from relay_gym.core.initial_states import sample_initial_states  # noqa: E402
from relay_gym.core.observations import set_entity_size, set_own_size  # noqa: E402
from relay_gym.core.rollout import rollout  # noqa: E402
from relay_gym.models.networks import SetActor, SetArch, observe  # noqa: E402
from relay_gym.models.set_model import (  # noqa: E402
    SetModelPolicy,
    load_set_policy,
    save_set_model,
)
from relay_gym.training.cli import parse_agents  # noqa: E402
from relay_gym.training.warm_start import demonstrations  # noqa: E402
from tests.helpers import scattered_engine  # noqa: E402


def set_demonstrations(cfg, n_states, seed, expert, action_type, scale):  # noqa: ANN001, ANN201
    """The set trainer's demonstrations of one K (own, entities by name)."""
    return demonstrations(cfg, n_states, seed, expert,
                          lambda e, a: dict(zip(("own", "ents"), observe(e, a), strict=True)),
                          action_type, scale=scale)  # fmt: skip


def _fixed_head_actor(bias: list[float], directional: bool = False) -> SetActor:
    arch = SetArch(jammer=False, directional=directional, hidden=8, embed=8,
                   action_type="continuous")  # fmt: skip
    actor = SetActor(arch)
    with torch.no_grad():
        actor.head.weight.zero_()
        actor.head.bias.copy_(torch.tensor(bias))
    return actor


def test_continuous_head_by_hand_at_any_k() -> None:
    actor = _fixed_head_actor([2.0, -0.3])  # a zero head: the mean is the bias everywhere
    assert actor.continuous and actor.arch.n_outputs == 2
    for K in (1, 4):
        own, ents = observe(scattered_engine(RelayConfig(n_agents=K), 3, seed=K))
        with torch.no_grad():
            # the mean clipped to [-1, 1]: (1, -0.3) for every drone
            np.testing.assert_allclose(actor.deterministic(own, ents).numpy(),
                                       np.tile([1.0, -0.3], (3, K, 1)), rtol=1e-6)  # fmt: skip
            dist = actor.distribution(own, ents)
            # log_std 0: the log density at the mean of a 2-D standard normal is -log(2 pi)
            at_mean = dist.log_prob(torch.tensor([2.0, -0.3]).expand(3, K, 2))
        assert at_mean.shape == (3, K)
        np.testing.assert_allclose(at_mean.numpy(), -math.log(2 * math.pi), rtol=1e-6)
    assert _fixed_head_actor([0.0, 0.0, 0.5], directional=True).arch.n_outputs == 3


def test_continuous_set_model_file_and_policy(tmp_path) -> None:
    actor = _fixed_head_actor([0.5, 1.5])
    cfg = RelayConfig(n_agents=2)
    path = save_set_model(actor, tmp_path / "m", config=cfg, n_agents_seen=[2],
                          frames_per_k={2: 10})  # fmt: skip
    meta = json.loads((tmp_path / "m.set.meta.json").read_text())
    assert meta["action_type"] == "continuous" and meta["arch"]["action_type"] == "continuous"
    for K in (1, 5):
        policy = load_set_policy(path, RelayConfig(n_agents=K))
        assert policy.action_type == "continuous"
        engine = RelayEngine(RelayConfig(n_agents=K), 4)
        engine.reset(sample_initial_states(engine.config, 4, np.random.default_rng(0)))
        acts = policy.act_batch(engine)
        assert acts.shape == (4, K, 2)
        np.testing.assert_allclose(acts, np.tile([0.5, 1.0], (4, K, 1)), rtol=1e-6)
    sampled = SetModelPolicy(actor, cfg, deterministic=False, seed=1)
    engine = RelayEngine(cfg, 64)
    engine.reset(sample_initial_states(cfg, 64, np.random.default_rng(0)))
    draws = sampled.act_batch(engine)
    assert np.abs(draws).max() <= 1.0 and draws[..., 0].std() > 0.3  # std 1, clipped


def test_discrete_model_files_without_an_action_type_still_load(tmp_path) -> None:
    arch = SetArch(jammer=False, directional=False, hidden=8, embed=8)
    actor = SetActor(arch)
    path = save_set_model(actor, tmp_path / "d", config=RelayConfig(n_agents=1),
                          n_agents_seen=[1], frames_per_k={1: 1})  # fmt: skip
    data = torch.load(path, weights_only=True)
    del data["arch"]["action_type"]  # as written before continuous set actors existed
    torch.save(data, path)
    assert load_set_policy(path, RelayConfig(n_agents=3)).action_type == "discrete"


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_set_demonstrations_are_the_experts_episodes(action_type: str) -> None:
    cfg = RelayConfig(n_agents=2, horizon_factor=1.0)
    demos = set_demonstrations(cfg, 5, 7, "baseline", action_type, scale=2.0)
    played = rollout(BaselinePolicy(cfg), cfg,
                     sample_initial_states(cfg, 5, np.random.default_rng(7)))  # fmt: skip
    # one row per game and step until the game ends
    assert len(demos) == int(played["T_del"].sum())
    assert demos.inputs["own"].shape == (len(demos), 2, set_own_size(cfg))
    assert demos.inputs["ents"].shape == (len(demos), 2, 1, set_entity_size(cfg))
    # the first 5 rows are step 0 of every game: the return of the whole episode is V (SPEC.md),
    # here divided by the scale
    np.testing.assert_allclose(demos.returns[:5].numpy() * 2.0, played["V"], rtol=1e-5,
                               atol=1e-6)  # fmt: skip
    if action_type == "continuous":
        assert demos.actions.shape == (len(demos), 2, 2) and demos.actions.abs().max() <= 1.0
    else:
        assert demos.actions.dtype == torch.int64 and int(demos.actions.max()) < 9


def test_pretraining_fits_the_actor_and_critic_to_every_k() -> None:
    from relay_gym.training.set_train import SetAdapter
    from relay_gym.training.settings import RunSettings, WarmStartSettings

    settings = RunSettings.from_dict({
        "algo": "set-mappo", "agents": 3, "action_type": "continuous", "seed": 0,
        "hyperparams": {"stage_agents": [1, 3], "hidden": 16, "embed": 16}})  # fmt: skip
    adapter = SetAdapter(settings)
    actor, critic = adapter.actor, adapter.critic
    # the adapter's demonstrations: the warm start's seed, every stage K, scaled returns
    from relay_gym.training.set_ppo import reward_scale

    demos = {K: set_demonstrations(cfg := RelayConfig(n_agents=K, horizon_factor=1.0), 12, 5,
                                   "baseline", "continuous", scale=reward_scale(cfg))
             for K in (1, 3)}  # fmt: skip

    def errors() -> tuple[float, float]:
        with torch.no_grad():
            a = np.mean([float(((actor(d.inputs["own"], d.inputs["ents"]) - d.actions) ** 2)
                               .mean()) for d in demos.values()])  # fmt: skip
            v = np.mean([float(((critic(d.inputs["own"], d.inputs["ents"]) - d.returns) ** 2)
                               .mean()) for d in demos.values()])  # fmt: skip
        return float(a), float(v)

    before = errors()
    ws = WarmStartSettings(n_states=12, epochs=30, batch_size=64, learning_rate=3e-3,
                           log_std=-1.5)  # fmt: skip
    rows, history = adapter.warm_start(ws, seed=5)
    assert rows == sum(len(d) for d in demos.values())
    after = errors()
    assert len(history) == 30 and set(history[0]) == {"actor", "critic"}
    assert after[0] < 0.5 * before[0] and after[1] < 0.5 * before[1]
    np.testing.assert_allclose(actor.log_std.detach().numpy(), [-1.5, -1.5])


def test_parse_agents_lists_and_ranges() -> None:
    assert parse_agents(None) is None
    assert parse_agents(["3"]) == [3]
    assert parse_agents(["1-3", "5"]) == [1, 2, 3, 5]
    assert parse_agents(["5", "1"]) == [5, 1]  # the order given: the stages' order
    for bad, match in ((["0"], ">= 1"), (["3-1"], "A <= B"), (["x"], "integer"),
                       (["1-3", "2"], "twice")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            parse_agents(bad)


def test_relay_train_agents_list_trains_one_warm_started_policy(tmp_path, relay_train) -> None:
    assert relay_train("--algo", "mappo", "--agents", "1", "3", "--out", str(tmp_path / "no")) == 2
    assert not (tmp_path / "no").exists()
    run = tmp_path / "r"
    code = relay_train(
        "--algo", "set-mappo", "--agents", "2", "1", "--action-type", "continuous",
        "--steps", "32", "--out", str(run), "--set", "n_games=4", "hyperparams.stage_steps=16",
        "hyperparams.n_steps=4", "hyperparams.minibatches=2", "hyperparams.epochs=1",
        "hyperparams.hidden=8", "hyperparams.embed=8", "eval.n_states=3",
        "warm_start={expert: baseline, n_states: 3, epochs: 1, batch_size: 32}",
    )  # fmt: skip
    assert code == 0
    import yaml

    config = yaml.safe_load((run / "config.yaml").read_text())
    assert config["settings"]["hyperparams"]["stage_agents"] == [2, 1]
    assert config["sources"]["set_by"]["hyperparams.stage_agents"] == "--agents"
    meta = json.loads((run / "final_model.set.meta.json").read_text())
    assert meta["action_type"] == "continuous" and meta["frames_per_k"] == {"1": 16, "2": 16}
    # the warm-started state is a checkpoint of its own, at game step 0, evaluated there
    assert (run / "checkpoints" / "checkpoint_000000000000.pt").exists()
    from tests.conftest import read_scalars

    assert read_scalars(run)["eval/V_over_baseline"][0][0] == 0
    record = json.loads((run / "status.json").read_text())["warm_start"]
    assert record["expert"] == "baseline"
    assert set(record["step_0"]) == {"success_rate", "V_mean", "V_over_baseline"}
    assert meta["extra"]["warm_start"] == record


def test_the_best_model_reaches_the_success_floor_first(tmp_path) -> None:
    from relay_gym.training.monitor import RunMonitor
    from relay_gym.training.run import RunFolder
    from relay_gym.training.settings import RunSettings

    monitor = RunMonitor(RunFolder(tmp_path), RunSettings(algo="set-mappo", steps=10))
    # (score, mean V, lowest success over the trained K) of five evaluations, by hand:
    # 0: none reached 98 % yet -> best by score; 1: the first at 98 % beats it though lower;
    # 2: higher score but 96 % -> not best; 3: at 99 % and above 1.02 -> best; 4: lower -> not
    best = [g for g, (score, v, success) in enumerate(
        [(1.04, 1.0, 0.97), (1.02, 1.0, 0.98), (1.03, 1.0, 0.96), (1.025, 1.0, 0.99),
         (1.021, 1.0, 0.99)]
    ) if monitor.record_eval(g, v, score=score, tier=int(success >= 0.98))]  # fmt: skip
    assert best == [0, 1, 3]
    assert monitor.best_score == pytest.approx(1.025)


def test_resume_keeps_the_agents_list(tmp_path, relay_train) -> None:
    run = str(tmp_path / "r")
    tiny = ["--set", "n_games=4", "hyperparams.stage_steps=16", "hyperparams.n_steps=4",
            "hyperparams.minibatches=2", "hyperparams.epochs=1", "hyperparams.hidden=8",
            "hyperparams.embed=8", "eval.n_states=2", "warm_start=null"]  # fmt: skip
    assert relay_train("--algo", "set-mappo", "--agents", "2", "1", "--steps", "32",
                       "--out", run, *tiny) == 0  # fmt: skip
    # the same list (or none) and a longer --steps continue the run: stages K = 2, 1, 2, 1
    assert relay_train("--algo", "set-mappo", "--agents", "2", "1", "--steps", "48",
                       "--out", run, "--resume") == 0  # fmt: skip
    assert relay_train("--algo", "set-mappo", "--steps", "64", "--out", run, "--resume") == 0
    status = json.loads((tmp_path / "r" / "status.json").read_text())
    assert status["frames_per_k"] == {"1": 32, "2": 32}
    # another list is a changed setting: refused
    assert relay_train("--algo", "set-mappo", "--agents", "1", "2", "--steps", "80",
                       "--out", run, "--resume") == 2  # fmt: skip
