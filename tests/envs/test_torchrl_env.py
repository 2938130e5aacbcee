"""The native TorchRL env (issue 11): specs, a hand-worked game, equality with RelayVectorEnv,
the episode metric fields, seeding and the training aids."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from tensordict import TensorDict  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

from relay_gym.core.config import SCENARIOS, RelayConfig  # noqa: E402
from relay_gym.core.initial_states import InitialStates, sample_initial_states  # noqa: E402
from relay_gym.envs.torchrl_env import GROUP, RelayTorchEnv, episode_metrics_of  # noqa: E402
from relay_gym.envs.vector_env import RelayVectorEnv  # noqa: E402
from relay_gym.training.aids import TrainingAids  # noqa: E402
from relay_gym.training.benchmarl_task import aided_engine_factory  # noqa: E402
from tests.helpers import table_budget_by_hand  # noqa: E402

GAMMA = 0.99
BUDGET_K1 = (0.008064426708540176, 0.24227644166893686, 0.447558811375325)  # SPEC.md, K = 1


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_check_env_specs_every_scenario(scenario):
    for action_type, observation in (("discrete", "local"), ("continuous", "maddpg")):
        env = RelayTorchEnv(
            3,
            config=RelayConfig.for_scenario(scenario, n_agents=3),
            action_type=action_type,
            observation=observation,
            seed=0,
        )
        check_env_specs(env, seed=1)


def test_spec_shapes_by_hand():
    # dir-jam, K = 3: local obs 4 + 4 (jammer) + 2 (antenna) + 1 (flag) + 2 * 5 (neighbours) = 21,
    # MADDPG obs 2 (K + 1) + K + 4 + 2K = 8 + 3 + 4 + 6 = 21, state 1 + 3 * 5 + 4 = 20
    cfg = RelayConfig.for_scenario("dir-jam", n_agents=3)
    env = RelayTorchEnv(5, config=cfg, action_type="discrete")
    assert env.batch_size == torch.Size([5])
    assert env.observation_spec[GROUP, "observation"].shape == (5, 3, 21)
    assert env.observation_spec["state"].shape == (5, 20)
    assert env.action_spec[GROUP, "action"].shape == (5, 3)
    assert env.action_spec[GROUP, "action"].space.n == 27
    assert env.reward_spec[GROUP, "reward"].shape == (5, 3, 1)
    cont = RelayTorchEnv(5, config=cfg, action_type="continuous")
    assert cont.action_spec[GROUP, "action"].shape == (5, 3, 3)


def _fixed(states: InitialStates):
    return lambda index: states.subset(np.asarray(index))


def test_hand_worked_delivery_in_two_steps():
    # K = 1, R = 1.8, the drone standing at (0.9, 0): step 1 the sender reaches it (0.9 <= 1),
    # the receiver is 1.8 away from the sender; step 2 the drone delivers. Staying costs 0, so
    # r_1 = 0, r_2 = gamma * budget, V = gamma^2 * budget, T_del = 2, D_tot = 0.
    cfg = RelayConfig(n_agents=1)
    states = InitialStates(
        R=np.array([1.8]),
        agent_pos=np.array([[[0.9, 0.0]]]),
        agent_phi=np.zeros((1, 1)),
        jammer_pos=np.array([[0.9, 1e6]]),
        jammer_vel=np.zeros((1, 2)),
    )
    env = RelayTorchEnv(1, config=cfg, action_type="discrete")
    env.initial_states_fn = _fixed(states)
    td = env.reset()
    budget = table_budget_by_hand(1.8, *BUDGET_K1)
    stay = TensorDict({GROUP: TensorDict({"action": torch.zeros(1, 1, dtype=torch.int64)},
                                         batch_size=(1, 1))}, batch_size=(1,))  # fmt: skip
    out1 = env.step(td.update(stay))["next"]
    assert out1[GROUP, "reward"].item() == pytest.approx(0.0, abs=1e-7)
    assert not out1["done"].item()
    assert out1[GROUP, "observation"][0, 0, -1].item() == 1.0  # the drone holds the message
    out2 = env.step(out1.clone().update(stay))["next"]
    assert out2[GROUP, "reward"].item() == pytest.approx(GAMMA * budget, rel=1e-6)
    assert out2["terminated"].item() and out2["done"].item() and not out2["truncated"].item()
    ep = out2["episode"]
    assert ep["success"].item() == 1.0
    assert ep["T_del"].item() == 2.0
    assert ep["D_tot"].item() == 0.0
    assert ep["V"].item() == pytest.approx(GAMMA**2 * budget, rel=1e-6)
    assert ep["budget"].item() == pytest.approx(budget, rel=1e-6)


@pytest.mark.parametrize("scenario", ["iso-jam", "dir"])
def test_same_games_as_relay_vector_env(scenario):
    n, K = 6, 3
    cfg = RelayConfig.for_scenario(scenario, n_agents=K, horizon_factor=1.0)
    states = sample_initial_states(cfg, n, np.random.default_rng(5))
    vec = RelayVectorEnv(num_envs=n, config=None, n_agents=K, directional=cfg.directional,
                         jammer=cfg.jammer, horizon_factor=1.0)  # fmt: skip
    obs, _ = vec.reset(options={"state": [states.as_dict(i) for i in range(n)]})
    env = RelayTorchEnv(n, config=cfg, action_type="continuous")
    env.initial_states_fn = _fixed(states)
    td = env.reset()
    np.testing.assert_allclose(td["state"].numpy(), obs, rtol=1e-6)
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    n_ends = 0
    for _ in range(cfg.max_steps):
        actions = rng.uniform(-1, 1, size=(n, K, cfg.action_dim)).astype(np.float32)
        obs, reward, terminated, truncated, _ = vec.step(actions)
        td[GROUP, "action"] = torch.from_numpy(actions)
        out = env.step(td)["next"]
        live = ~ended  # games still in their first episode in both envs
        team = np.repeat(reward[live, None], K, axis=1)
        got = out[GROUP, "reward"].numpy()[live, :, 0]
        np.testing.assert_allclose(got, team, rtol=1e-5, atol=1e-6)
        np.testing.assert_array_equal(out["terminated"].numpy()[live, 0], terminated[live])
        np.testing.assert_array_equal(out["truncated"].numpy()[live, 0], truncated[live])
        np.testing.assert_allclose(out["state"].numpy()[live], obs[live], rtol=1e-5, atol=1e-6)
        n_ends += int((terminated | truncated)[live].sum())
        ended |= terminated | truncated
        td = out.clone()
        if ended.all():
            break
    assert ended.all() and n_ends == n  # every game ended once, at the same step in both


def test_episode_fields_at_the_ends_of_a_collected_rollout():
    cfg = RelayConfig(n_agents=2, horizon_factor=0.3)  # short games: every one truncates
    env = RelayTorchEnv(4, config=cfg, action_type="discrete", seed=3)
    T = cfg.max_steps
    data = env.rollout(2 * T, break_when_any_done=False)  # TorchRL resets the ended games
    metrics = episode_metrics_of(data)
    dones = int(data["next", "done"].sum())
    assert dones >= 4
    for name, value in metrics.items():
        assert value.shape == (dones,), name
    # a truncated episode: success 0, T_del = T_max, V = -discounted cost <= 0
    lost = metrics["success"] == 0
    assert torch.all(metrics["T_del"][lost] == T)
    assert torch.all(metrics["V"][lost] <= 0)
    assert torch.all(metrics["D_tot"] <= 2 * T * cfg.sigma_p + 1e-5)  # 2 drones, sigma_p a step


def test_seed_gives_game_i_the_states_of_seed_plus_i():
    cfg = RelayConfig(n_agents=3)
    a = RelayTorchEnv(3, config=cfg, seed=11).reset()
    b = RelayTorchEnv(3, config=cfg, seed=11).reset()
    torch.testing.assert_close(a["state"], b["state"])
    one = sample_initial_states(cfg, 1, np.random.default_rng(13))  # game 2 of seed 11
    assert a["state"][2, 0].item() == pytest.approx(float(one.R[0]), rel=1e-6)


def test_aids_pay_the_bonus_before_its_share_only():
    # K = 1 hand-worked game again: with the bonus, step 1 pays +0.25 (the drone receives from
    # the sender base) and step 2 pays +1.0 (it delivers); the episode V stays gamma^2 budget.
    cfg = RelayConfig(n_agents=1)
    states = InitialStates(np.array([1.8]), np.array([[[0.9, 0.0]]]), np.zeros((1, 1)),
                           np.array([[0.9, 1e6]]), np.zeros((1, 2)))  # fmt: skip
    aids = TrainingAids.from_dict({"bonus": {"share": 0.5}})
    budget = table_budget_by_hand(1.8, *BUDGET_K1)
    for progress, bonus in ((0.1, (0.25, 1.0)), (0.6, (0.0, 0.0))):
        env = RelayTorchEnv(1, config=cfg, action_type="discrete",
                            engine_factory=aided_engine_factory(aids))  # fmt: skip
        env.initial_states_fn = _fixed(states)
        env.progress = progress
        td = env.reset()
        td[GROUP, "action"] = torch.zeros(1, 1, dtype=torch.int64)
        out1 = env.step(td)["next"]
        out1[GROUP, "action"] = torch.zeros(1, 1, dtype=torch.int64)
        out2 = env.step(out1.clone())["next"]
        assert out1[GROUP, "reward"].item() == pytest.approx(bonus[0], abs=1e-6)
        assert out2[GROUP, "reward"].item() == pytest.approx(GAMMA * budget + bonus[1], rel=1e-6)
        assert out2["episode", "V"].item() == pytest.approx(GAMMA**2 * budget, rel=1e-6)


def test_bad_arguments():
    with pytest.raises(ValueError, match="observation"):
        RelayTorchEnv(2, observation="global")
    with pytest.raises(ValueError, match="n_games"):
        RelayTorchEnv(0)
    with pytest.raises(ValueError, match="unknown keyword"):
        RelayTorchEnv(2, n_drones=3)
