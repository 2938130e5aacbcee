"""The PettingZoo ParallelEnv view: PettingZoo's checkers, and episode ends on hand-built states."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
from gymnasium import spaces  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

from relay_gym.core.config import SCENARIOS, RelayConfig  # noqa: E402
from relay_gym.envs.pettingzoo_env import RelayParallelEnv, parallel_env  # noqa: E402

KINDS = ("local", "maddpg", "global")


@pytest.mark.parametrize("scenario", list(SCENARIOS))
@pytest.mark.parametrize("n_agents", [1, 3, 5])
@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_pettingzoo_checkers(scenario: str, n_agents: int, action_type: str) -> None:
    kind = KINDS[(n_agents + len(scenario)) % 3]  # every kind meets several scenarios
    kwargs = dict(
        config=RelayConfig.for_scenario(scenario, n_agents),
        action_type=action_type,
        observation=kind,
    )
    parallel_api_test(parallel_env(**kwargs), num_cycles=200)
    parallel_seed_test(lambda: parallel_env(**kwargs), num_cycles=200)


def test_agents_and_spaces() -> None:
    env = parallel_env(n_agents=3, directional=True, jammer=True, action_type="discrete")
    assert isinstance(env, RelayParallelEnv)
    assert env.possible_agents == ["drone_0", "drone_1", "drone_2"]
    assert env.action_space("drone_1") == spaces.Discrete(27)
    # local, dir-jam, K = 3: 4 + 4 + 2 + 1 + 2 * 5 = 21
    assert env.observation_space("drone_2").shape == (21,)
    assert len(env.observation_names("drone_2")) == 21
    cont = parallel_env(n_agents=2, directional=False, observation="maddpg")
    assert cont.action_space("drone_0") == spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    # maddpg, iso, K = 2: 2 * 3 + 2 = 8; global state 1 + 2 * 3 = 7
    assert cont.observation_space("drone_0").shape == (8,)
    assert cont.state_space.shape == (7,)


def stay(env: RelayParallelEnv) -> dict[str, np.ndarray]:
    return {a: np.zeros(env.config.action_dim, dtype=np.float32) for a in env.agents}


def test_delivery_terminates_every_drone_with_team_reward() -> None:
    # K = 1, R = 1.5, the drone at (0.75, 0) stays. Step 1: the sender reaches it (d = 0.75,
    # SINR = 1 / 0.5625 >= 1); the sender cannot reach r (SINR = 1 / 2.25 < 1). Step 2: it
    # delivers (d = 0.75). budget(1.5; 1) = 0.008064426708540176 * 2.25
    # + 0.24227644166893686 * 1.5 + 0.447558811375325 = 0.8291184337.
    budget = 0.008064426708540176 * 2.25 + 0.24227644166893686 * 1.5 + 0.447558811375325
    env = parallel_env(n_agents=1)
    obs, infos = env.reset(options={"state": {"R": 1.5, "agent_pos": [[0.75, 0.0]]}})
    np.testing.assert_allclose(obs["drone_0"], [-0.75, 0, 0.75, 0, 0], atol=1e-6)
    obs, rew, term, trunc, infos = env.step(stay(env))
    assert rew == {"drone_0": 0.0} and term == {"drone_0": False} and trunc == {"drone_0": False}
    assert obs["drone_0"][-1] == 1.0  # it holds the message now
    obs, rew, term, trunc, infos = env.step(stay(env))
    # reward = -cost + gamma * budget = 0.99 * 0.8291184337 = 0.8208272494
    assert rew["drone_0"] == pytest.approx(0.99 * budget, abs=1e-12)
    assert term == {"drone_0": True} and trunc == {"drone_0": False}
    metrics = infos["drone_0"]["episode_metrics"]
    # V = gamma^T budget with T = 2
    assert metrics == {
        "success": True,
        "T_del": 2,
        "D_tot": 0.0,
        "V": pytest.approx(0.99**2 * budget, abs=1e-12),
        "budget": pytest.approx(budget, abs=1e-12),
    }
    assert env.agents == []


def test_truncation_at_t_max_for_every_drone() -> None:
    # K = 2 far from the sender (distances sqrt(2.5^2 + 3^2) = 3.9 > 1) never get the message;
    # T_max (K = 2, C_time = 1.5) = ceil(1.5 ((1.1 * 6 + 2) / 0.2 + 2)) = ceil(67.5) = 68
    env = parallel_env(n_agents=2)
    state = {"R": 5.0, "agent_pos": [[2.5, 3.0], [2.5, -3.0]]}
    env.reset(options={"state": state})
    for t in range(1, 69):
        _, rew, term, trunc, infos = env.step(stay(env))
        assert not any(term.values())
        assert all(trunc.values()) == (t == 68) and any(trunc.values()) == (t == 68)
        assert rew == {"drone_0": 0.0, "drone_1": 0.0}
    assert infos["drone_1"]["episode_metrics"]["success"] is False
    assert infos["drone_1"]["episode_metrics"]["T_del"] == 68
    assert env.agents == []
    with pytest.raises(ValueError, match="reset"):
        env.step({})


def test_state_is_the_global_state() -> None:
    env = parallel_env(n_agents=2, directional=True, jammer=True)
    state = {
        "R": 3.0,
        "agent_pos": [[1.0, 0.0], [1.0, 2.0]],
        "agent_phi": [math.pi / 2, math.pi],
        "jammer_pos": [1.5, 1.0],
        "jammer_vel": [0.1, 0.0],
    }
    env.reset(options={"state": state})
    # R; x, y, cos, sin, b per drone; jammer position and velocity
    np.testing.assert_allclose(
        env.state(), [3, 1, 0, 0, 1, 0, 1, 2, -1, 0, 0, 1.5, 1, 0.1, 0], atol=1e-6
    )
    assert env.state() in env.state_space


def test_seeded_resets_repeat_and_differ() -> None:
    env = parallel_env(n_agents=3)
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not np.array_equal(a["drone_0"], c["drone_0"])


def test_bad_actions_raise() -> None:
    env = parallel_env(n_agents=2, action_type="discrete")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="missing agents \\['drone_1'\\]"):
        env.step({"drone_0": 1})
    with pytest.raises(ValueError, match="allowed: 0..8"):
        env.step({"drone_0": 1, "drone_1": 9})
    with pytest.raises(ValueError, match="unknown keyword arguments \\['n_drones'\\]"):
        parallel_env(n_drones=3)
