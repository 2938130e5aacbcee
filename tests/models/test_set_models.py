"""Team-size-invariant set actor and critic: one state dict at every K, invariance to renumbering
the drones, the input squashing and pooling by hand, files and the harness policy."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.core.engine import RelayEngine  # noqa: E402
from relay_gym.core.rollout import rollout  # noqa: E402
from relay_gym.evaluation.states import sample_states  # noqa: E402
from relay_gym.models import set_model  # noqa: E402
from relay_gym.models.networks import (  # noqa: E402
    SetActor,
    SetArch,
    SetCritic,
    _pool,
    _squash,
    observe,
)
from relay_gym.models.set_model import SetModelPolicy, load_set_policy, save_set_model  # noqa: E402
from tests.helpers import scattered_engine  # noqa: E402


def test_squash_and_pool_by_hand() -> None:
    x = torch.tensor([[3.0, 4.0, 7.0, math.e - 1]])
    # pair (3, 4): |p| = 5 -> (3/6, 4/6, log 6); column 3 -> log(e) = 1; column 2 as it is
    out = _squash(x, pairs=[0], logs=[3])
    np.testing.assert_allclose(out.numpy(), [[0.5, 4 / 6, math.log(6), 7.0, 1.0]], rtol=1e-6)
    # mean and max over the set axis: [[1, 2], [3, 0]] -> mean (2, 1), max (3, 2)
    pooled = _pool(torch.tensor([[[1.0, 2.0], [3.0, 0.0]]]), dim=-2)
    np.testing.assert_allclose(pooled.numpy(), [[2, 1, 3, 2]])
    assert _pool(torch.zeros(4, 0, 3), dim=-2).shape == (4, 6)
    assert float(_pool(torch.zeros(4, 0, 3), dim=-2).abs().sum()) == 0.0


@pytest.mark.parametrize("scenario", ["iso", "dir-jam"])
def test_one_state_dict_runs_at_every_k(scenario: str) -> None:
    torch.manual_seed(0)
    cfg1 = RelayConfig.for_scenario(scenario, n_agents=1)
    arch = SetArch(jammer=cfg1.jammer, directional=cfg1.directional, hidden=16, embed=16)
    actor, critic = SetActor(arch), SetCritic(arch)
    copy_actor, copy_critic = SetActor(arch), SetCritic(arch)
    copy_actor.load_state_dict(actor.state_dict())
    copy_critic.load_state_dict(critic.state_dict())
    n_actions = 27 if cfg1.directional else 9
    for K in (1, 3, 9, 20):
        cfg = RelayConfig.for_scenario(scenario, n_agents=K)
        own, ents = observe(scattered_engine(cfg, 5, seed=K))
        with torch.no_grad():
            logits = actor(own, ents)
            value = critic(own, ents)
            assert logits.shape == (5, K, n_actions) and value.shape == (5,)
            assert torch.isfinite(logits).all() and torch.isfinite(value).all()
            torch.testing.assert_close(copy_actor(own, ents), logits)
            torch.testing.assert_close(copy_critic(own, ents), value)


@pytest.mark.parametrize("scenario", ["iso", "dir-jam"])
def test_outputs_invariant_to_renumbering_drones(scenario: str) -> None:
    torch.manual_seed(1)
    K = 6
    cfg = RelayConfig.for_scenario(scenario, n_agents=K)
    arch = SetArch(jammer=cfg.jammer, directional=cfg.directional, hidden=16, embed=16)
    actor, critic = SetActor(arch), SetCritic(arch)
    a, b = scattered_engine(cfg, 4, seed=3), scattered_engine(cfg, 4, seed=3)
    perm = np.array([0, 4, 2, 5, 1, 3])  # new drone j is old drone perm[j]; drone 0 kept
    b.pos[:] = a.pos[:, perm]
    b.phi[:] = a.phi[:, perm]
    b.holds[:] = a.holds[:, perm]
    with torch.no_grad():
        la, lb = actor(*observe(a)), actor(*observe(b))
        # drone 0 sees the same drones in another order: the same logits
        torch.testing.assert_close(lb[:, 0], la[:, 0], rtol=1e-5, atol=1e-5)
        # every drone keeps its logits under its new number
        torch.testing.assert_close(lb, la[:, perm], rtol=1e-5, atol=1e-5)
        torch.testing.assert_close(critic(*observe(b)), critic(*observe(a)), rtol=1e-5, atol=1e-5)
    # and the network is not constant: another drone sees something else
    assert not torch.allclose(la[:, 0], la[:, 1])


def test_file_round_trip_and_play_at_unseen_k(tmp_path) -> None:
    torch.manual_seed(2)
    train_cfg = RelayConfig(n_agents=3, horizon_factor=1.0)
    actor = SetActor(SetArch(jammer=False, directional=False, hidden=16, embed=16))
    path = save_set_model(
        actor, tmp_path / "final_model", config=train_cfg, n_agents_seen=[3, 1],
        frames_per_k={1: 10, 3: 20},
    )  # fmt: skip
    meta = json.loads((tmp_path / "final_model.set.meta.json").read_text())
    assert meta["team_size_invariant"] is True and meta["n_agents_seen"] == [1, 3]
    assert meta["frames_per_k"] == {"1": 10, "3": 20} and meta["format"] == "relay-gym-set"
    assert path.name == "final_model.set.pt"
    from relay_gym.models.formats import find_model, meta_path

    assert meta_path(path).name == "final_model.set.meta.json"
    described = set_model.describe(meta)
    assert described.endswith("iso, trained on K=1,3, recipe: unknown, 30 game steps")
    assert set_model.read_metadata(path)["n_agents_seen"] == [1, 3]
    assert find_model(path).format.name == "set model"
    assert find_model(tmp_path).format.name == "set model"
    assert find_model(tmp_path / "other.pt").format.name == "torch model"
    cfg7 = RelayConfig(n_agents=7)
    policy = load_set_policy(tmp_path, cfg7)
    states = sample_states(cfg7, 6, 5)
    metrics = rollout(policy, cfg7, states)
    assert metrics["V"].shape == (6,)
    # the loaded weights give the saved actor's actions
    engine = RelayEngine(cfg7, 6)
    engine.reset(states)
    direct = SetModelPolicy(actor, cfg7).act_batch(engine)
    np.testing.assert_array_equal(policy.act_batch(engine), direct)
    with pytest.raises(ValueError, match="scenario"):
        load_set_policy(tmp_path, RelayConfig(n_agents=3, jammer=True))


def test_stochastic_actions_are_seeded() -> None:
    torch.manual_seed(4)
    cfg = RelayConfig(n_agents=4)
    actor = SetActor(SetArch(jammer=False, directional=False, hidden=8, embed=8))
    engine = scattered_engine(cfg, 50, seed=9)
    a = SetModelPolicy(actor, cfg, deterministic=False, seed=1).act_batch(engine)
    b = SetModelPolicy(actor, cfg, deterministic=False, seed=1).act_batch(engine)
    c = SetModelPolicy(actor, cfg, deterministic=False, seed=2).act_batch(engine)
    assert a.shape == (50, 4) and a.min() >= 0 and a.max() < 9
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    engine.w[:10] = 2  # ended games get action 0
    d = SetModelPolicy(actor, cfg, deterministic=False, seed=1).act_batch(engine)
    assert (d[:10] == 0).all()


def test_a_set_run_folder_without_a_final_model_plays_its_best_then_its_checkpoint(tmp_path):
    # load_set_actor looked only for final_model.set.pt
    torch.manual_seed(3)
    cfg = RelayConfig(n_agents=2)
    run = tmp_path / "run"
    saved = {}
    for name in ("checkpoints/step_000000000100", "best_model"):
        actor = SetActor(SetArch(jammer=False, directional=False, hidden=8, embed=8))
        save_set_model(actor, run / name, config=cfg, n_agents_seen=[2], frames_per_k={2: 100},
                       warm_start=None)  # fmt: skip
        saved[name] = actor.head.weight.detach().clone()
    loaded, meta = set_model.load_set_actor(run)
    assert torch.equal(loaded.head.weight, saved["best_model"]) and meta["warm_start"] is None
    (run / "best_model.set.pt").unlink()
    loaded, _ = set_model.load_set_actor(run)
    assert torch.equal(loaded.head.weight, saved["checkpoints/step_000000000100"])
    assert sorted(p.name for p in run.rglob("*") if ".partial" in p.name or ".tmp" in p.name) == []
