"""The SB3 set features extractor: one state dict for the slot policies of every K."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402

from relay_gym import slot_vec_env  # noqa: E402
from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.training.set_sb3 import set_policy_kwargs  # noqa: E402


def _model(K: int) -> PPO:
    venv = slot_vec_env(2, n_agents=K, observation="set", action_type="discrete", seed=0)
    kwargs = set_policy_kwargs(RelayConfig(n_agents=K), hidden=8, embed=8)
    return PPO("MlpPolicy", venv, n_steps=8, batch_size=8, policy_kwargs=kwargs, device="cpu")


def test_state_dict_is_the_same_at_every_k() -> None:
    m3, m7 = _model(3), _model(7)
    sd3 = m3.policy.state_dict()
    shapes7 = {k: tuple(v.shape) for k, v in m7.policy.state_dict().items()}
    assert {k: tuple(v.shape) for k, v in sd3.items()} == shapes7
    m7.policy.load_state_dict(sd3)  # the K = 3 weights run at K = 7
    obs = m7.get_env().reset()
    actions, _ = m7.predict(obs, deterministic=True)
    assert actions.shape == (14,) and np.all((actions >= 0) & (actions < 9))
    m3.learn(16)  # it trains


def test_refuses_rows_of_another_kind() -> None:
    venv = slot_vec_env(2, n_agents=3, observation="local", seed=0)
    with pytest.raises(ValueError, match="not set rows"):
        PPO("MlpPolicy", venv, policy_kwargs=set_policy_kwargs(RelayConfig(n_agents=3)))


# ------------------------------------------------------------------ which others a drone pools
def test_nearest_entities_keeps_the_m_smallest_distances_nearest_first() -> None:
    import torch

    from relay_gym.training.set_sb3 import nearest_entities

    # four entities (dx, distance); distances 3, 1, 2, 5: the two nearest are rows 1 and 2
    ents = torch.tensor([[[0.0, 3.0], [10.0, 1.0], [20.0, 2.0], [30.0, 5.0]]])
    near = nearest_entities(ents, distance_column=1, m=2)
    assert near.tolist() == [[[10.0, 1.0], [20.0, 2.0]]]
    assert nearest_entities(ents, 1, 4).tolist() == ents.tolist()  # K - 1 <= M: all of them
    assert nearest_entities(ents[:, :0], 1, 2).shape == (1, 0, 2)  # K = 1: the empty set


def _extractor(K: int, nearest: int | None):  # noqa: ANN202 - a SetFeaturesExtractor
    import torch

    from relay_gym.core.observation_spec import ObservationSpec
    from relay_gym.training.set_sb3 import SetFeaturesExtractor

    space = ObservationSpec(observation="set").observation_space(RelayConfig(n_agents=K))
    torch.manual_seed(0)
    return SetFeaturesExtractor(space, hidden=8, embed=8, nearest=nearest)


def test_nearest_m_pools_exactly_the_m_nearest_other_drones() -> None:
    import torch

    from relay_gym.core.observations import set_entity_size, set_own_size

    cfg = RelayConfig(n_agents=1)
    own_dim, ent_dim = set_own_size(cfg), set_entity_size(cfg)  # 7, 6 (SPEC: iso layout)
    assert (own_dim, ent_dim) == (7, 6)
    rng = np.random.default_rng(3)
    own = rng.normal(size=own_dim)
    ents = rng.normal(size=(4, ent_dim))
    ents[:, 3] = [4.0, 0.5, 9.0, 1.5]  # the distance column: entities 1 and 3 are the nearest
    row5 = np.concatenate([own, ents.reshape(-1)]).astype(np.float32)
    row3 = np.concatenate([own, ents[[1, 3]].reshape(-1)]).astype(np.float32)
    near2, full = _extractor(5, nearest=2), _extractor(3, nearest=None)
    full.load_state_dict(near2.state_dict())
    with torch.no_grad():
        a = near2(torch.from_numpy(row5)[None])
        b = full(torch.from_numpy(row3)[None])
        c = full(torch.from_numpy(row5)[None])  # all four others: another embedding
    np.testing.assert_allclose(a.numpy(), b.numpy(), rtol=1e-6, atol=1e-6)
    assert not np.allclose(a.numpy(), c.numpy(), atol=1e-4)


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_nearest_must_be_a_positive_integer(bad) -> None:
    with pytest.raises(ValueError, match="nearest: got"):
        _extractor(3, nearest=bad)


# ------------------------------------------------------------------ relay-train and relay-eval
def _tiny_set_run(run, *extra: str) -> int:  # noqa: ANN001
    from relay_gym.training.cli import main as train_main
    from tests.conftest import ON_POLICY_TINY, SB3_TINY

    return train_main(["--algo", "ppo", "--agents", "3", "--steps", "400", "--seed", "1",
                       "--out", str(run), "--no-progress", "--set", *SB3_TINY, *ON_POLICY_TINY,
                       "observation=set", "action_type=continuous", *extra])  # fmt: skip


def test_relay_train_writes_a_team_size_invariant_model_that_plays_any_k(tmp_path) -> None:
    import json

    import torch

    from relay_gym.core.engine import RelayEngine
    from relay_gym.core.initial_states import sample_initial_states
    from relay_gym.models.sb3 import load_sb3_policy

    run = tmp_path / "run"
    assert _tiny_set_run(run, "hyperparams.policy_kwargs.features_extractor_kwargs.hidden=8") == 0
    meta = json.loads((run / "final_model.meta.json").read_text())
    assert meta["observation"] == "set" and meta["team_size_invariant"] is True
    assert meta["n_agents_seen"] == [3] and meta["n_agents"] == 3
    # played at K = 6: the same actions as the K = 3 weights loaded into a policy built at K = 6
    cfg6 = RelayConfig.for_scenario("iso", 6)
    policy = load_sb3_policy(run, cfg6)
    engine = RelayEngine(cfg6, 5)
    engine.reset(sample_initial_states(cfg6, 5, np.random.default_rng(7)))
    got = policy.act_batch(engine)
    assert got.shape == (5, 6, 2)
    fresh = PPO("MlpPolicy", slot_vec_env(1, n_agents=6, observation="set", seed=0),
                policy_kwargs=policy.model.policy_kwargs, device="cpu")  # fmt: skip
    fresh.policy.load_state_dict(policy.model.policy.state_dict())
    rows = torch.from_numpy(policy.observations(engine, np.arange(5)))
    with torch.no_grad():
        want = fresh.policy._predict(rows, deterministic=True).numpy()
    np.testing.assert_allclose(got.reshape(-1, 2), np.clip(want, -1, 1), rtol=1e-5, atol=1e-6)


def test_a_set_observation_under_a_flat_mlp_stays_tied_to_its_k(tmp_path) -> None:
    from relay_gym.models.sb3 import load_sb3_policy, save_sb3_model

    venv = slot_vec_env(1, n_agents=3, observation="set", seed=0)
    path = save_sb3_model(PPO("MlpPolicy", venv, n_steps=8, batch_size=8, device="cpu"),
                          tmp_path / "flat", venv)  # fmt: skip
    with pytest.raises(ValueError, match="trained for K=3, requested K=4"):
        load_sb3_policy(path, RelayConfig.for_scenario("iso", 4))


@pytest.mark.parametrize("extra,message", [
    (["critic=global"], "observation: 'set' needs --view slot and --critic local"),
    (["view=game", "warm_start=null"], "observation: 'set' needs --view slot"),
    (["hyperparams.policy_kwargs.features_extractor_kwargs.width=8"], "unknown keys ['width']"),
    (["hyperparams.policy_kwargs.features_extractor_kwargs.nearest=0"], "nearest: got 0"),
])  # fmt: skip
def test_bad_set_settings_are_refused_before_the_run(tmp_path, capsys, extra, message) -> None:
    run = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        _tiny_set_run(run, *extra)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not run.exists()
