"""Hand-built games played through the env: holders per step, delivery step, rewards, metrics.

Every expected number is derived in the comments from SPEC.md's rules.
"""

import math

import numpy as np
import pytest

from relay_gym.core.budget import BUDGET_TABLE
from relay_gym.core.config import RelayConfig, horizon
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import initial_state_from_dict
from relay_gym.envs.env import RelayEnv
from tests.helpers import GAMMA, discounted_sum, play, table_budget_by_hand


def test_single_drone_carries_to_receiver():
    # K = 1, R = 3, drone at (0.5, 0), moving +0.2 in x every step (action (1, 0)).
    # Step 0: moves to 0.7, within 1 of the sender -> holds after step 0.
    # Delivery needs a holder before the step and |R - x| <= 1 after the move: x >= 2.
    # After step j the drone is at 0.5 + 0.2 (j + 1): step 6 -> 1.9 (no), step 7 -> 2.1 (yes).
    # So w_8 = 1: T_del = 8, D_tot = 8 * 0.2 = 1.6, cost 0.5 * 0.04 = 0.02 per step.
    env = RelayEnv(n_agents=1)
    env.reset(options={"state": {"R": 3.0, "agent_pos": [[0.5, 0.0]]}})
    rewards, holders, info = play(env, [np.array([[1.0, 0.0]], dtype=np.float32)] * 20)
    assert len(rewards) == 8
    assert [h.tolist() for h in holders] == [[True]] * 8
    budget = table_budget_by_hand(3.0, *BUDGET_TABLE[1])
    assert budget == pytest.approx(1.246968, abs=1e-6)  # 0.072580 + 0.726829 + 0.447559
    expected_rewards = [-0.02] * 7 + [-0.02 + GAMMA * budget]
    assert rewards == pytest.approx(expected_rewards, abs=1e-12)
    m = info["episode_metrics"]
    assert m["success"] is True and m["T_del"] == 8
    assert m["D_tot"] == pytest.approx(1.6)
    expected_v = GAMMA**8 * budget - 0.02 * sum(GAMMA**t for t in range(8))
    assert m["V"] == pytest.approx(expected_v, abs=1e-12)
    assert discounted_sum(rewards) == pytest.approx(m["V"], abs=1e-12)


def test_one_hop_per_step():
    # K = 2, R = 2.5, drones still at (0.9, 0) and (1.8, 0).
    # Step 0: drone 0 hears the sender (0.9); drone 1 is 1.8 from the sender and drone 0 did not
    #         hold before the step -> holders [T, F].
    # Step 1: drone 0 (holder) -> drone 1 at 0.9 -> [T, T]; drone 0 -> r is 1.6: no delivery.
    # Step 2: drone 1 (holder) -> r at 0.7: delivered, T = 3, no cost: V = gamma^3 budget.
    env = RelayEnv(n_agents=2)
    env.reset(options={"state": {"R": 2.5, "agent_pos": [[0.9, 0.0], [1.8, 0.0]]}})
    still = np.zeros((2, 2), dtype=np.float32)
    rewards, holders, info = play(env, [still] * 10)
    assert [h.tolist() for h in holders] == [[True, False], [True, True], [True, True]]
    m = info["episode_metrics"]
    assert m["T_del"] == 3 and m["success"] and m["D_tot"] == 0.0
    budget = table_budget_by_hand(2.5, *BUDGET_TABLE[2])
    assert rewards == pytest.approx([0.0, 0.0, GAMMA * budget])
    assert m["V"] == pytest.approx(GAMMA**3 * budget)


def test_sender_reaches_receiver_at_range_edge():
    # K = 1, R = 1 exactly: SINR of s -> r is 1 = SINR_0, which counts (tolerance). T = 1 and
    # V = gamma * budget(1; 1) = 0.99 * 0.6979.
    env = RelayEnv(n_agents=1)
    env.reset(options={"state": {"R": 1.0, "agent_pos": [[3.0, 3.0]]}})
    _, reward, terminated, truncated, info = env.step(np.zeros((1, 2), dtype=np.float32))
    assert terminated and not truncated and info["delivered"]
    assert info["holders"].tolist() == [False]  # the drone is far away
    assert info["episode_metrics"]["V"] == pytest.approx(0.99 * 0.6979, abs=1e-4)
    assert reward == pytest.approx(0.99 * 0.6979, abs=1e-4)


def test_directional_drone_must_turn_before_delivering():
    # K = 1 directional, R = 1.9, drone at (0.9, 0) facing phi = pi (away from r), turning
    # +pi/8 each step (a = (0, 0, 1)), not moving.
    # Step 0: hears the isotropic sender at 0.9 -> holds. r is at d = 1 on the +x axis.
    # After step j, phi = pi + (j + 1) pi/8, theta = -phi (wrapped). Delivery needs g >= 1:
    # 2 cos(pi sin|theta| / 2) >= 1  <=>  sin|theta| <= 2/3  <=>  |theta| <= 0.7297.
    # j = 5: |theta| = 2 pi/8 = 0.785 (g = 0.888): no. j = 6: |theta| = pi/8 (g = 1.649): yes.
    # So T = 7; every step costs c_phi (pi/8)^2 = 0.1 * 0.1542126 = 0.01542126.
    env = RelayEnv(n_agents=1, directional=True)
    env.reset(options={"state": {"R": 1.9, "agent_pos": [[0.9, 0.0]], "agent_phi": [math.pi]}})
    turn = np.array([[0.0, 0.0, 1.0]], dtype=np.float32)
    rewards, holders, info = play(env, [turn] * 20)
    assert len(rewards) == 7 and info["episode_metrics"]["T_del"] == 7
    cost = 0.1 * (math.pi / 8) ** 2
    budget = table_budget_by_hand(1.9, *BUDGET_TABLE[1])
    assert rewards[:6] == pytest.approx([-cost] * 6)
    expected_v = GAMMA**7 * budget - cost * sum(GAMMA**t for t in range(7))
    assert info["episode_metrics"]["V"] == pytest.approx(expected_v, abs=1e-12)


def test_jammer_blocks_pickup_near_receiver():
    # K = 1 jammed, R = 3, drone still at (0.7, 0). Jammer still (velocity 0), inside its area C:
    # at (2.7, 0.0): d_j = 2, SINR = 1 / (0.49 (1 + 3/4)) = 1.166 -> picks up at step 0;
    # at (0.7, 1.0): d_j = 1, SINR = 1 / (0.49 * 4) = 0.510 -> never picks up.
    for jam, expected in (([2.7, 0.0], True), ([0.7, 1.0], False)):
        env = RelayEnv(n_agents=1, jammer=True)
        state = {"R": 3.0, "agent_pos": [[0.7, 0.0]], "jammer_pos": jam,
                 "jammer_vel": [0.0, 0.0]}  # fmt: skip
        env.reset(options={"state": state})
        _, _, _, _, info = env.step(np.zeros((1, 2), dtype=np.float32))
        assert info["holders"].tolist() == [expected]


def test_jammer_reflects_at_area_edge():
    # C is the set within 1.5 of [(0,0), (3,0)]. Jammer at (1.5, 1.45) moving (0, 0.1):
    # step 0: inside -> (1.5, 1.55); step 1: outside -> velocity flips -> (1.5, 1.45);
    # step 2: inside -> (1.5, 1.35). At the sender cap: (-1.45, 0) moving (-0.1, 0):
    # -> (-1.55, 0), then outside -> (-1.45, 0).
    cfg = RelayConfig(n_agents=1, jammer=True)
    engine = RelayEngine(cfg, 2)
    states = [
        {"R": 3.0, "agent_pos": [[5.0, 5.0]], "jammer_pos": [1.5, 1.45], "jammer_vel": [0.0, 0.1]},
        {
            "R": 3.0,
            "agent_pos": [[5.0, 5.0]],
            "jammer_pos": [-1.45, 0.0],
            "jammer_vel": [-0.1, 0.0],
        },
    ]
    from relay_gym.core.initial_states import InitialStates

    engine.reset(InitialStates.concatenate([initial_state_from_dict(cfg, s) for s in states]))
    seen = []
    for _ in range(3):
        engine.step(np.zeros((2, 1, 2)))
        seen.append(engine.jam_pos.copy())
    assert seen[0] == pytest.approx(np.array([[1.5, 1.55], [-1.55, 0.0]]))
    assert seen[1] == pytest.approx(np.array([[1.5, 1.45], [-1.45, 0.0]]))
    assert seen[2] == pytest.approx(np.array([[1.5, 1.35], [-1.35, 0.0]]))


def test_clipping_of_long_and_diagonal_moves():
    # Continuous a = (1, 1): dp = 0.2 (1, 1), length 0.2828 -> scaled to 0.2 (0.7071, 0.7071)
    # = (0.141421, 0.141421); cost 0.5 * 0.2^2 = 0.02 (clipped value). Engine dp = (0.6, 0)
    # -> (0.2, 0); dphi = 1.0 rad -> pi/8.
    env = RelayEnv(n_agents=1)
    env.reset(options={"state": {"R": 4.0, "agent_pos": [[2.0, 2.0]]}})
    _, reward, _, _, _ = env.step(np.array([[1.0, 1.0]], dtype=np.float32))
    assert env.engine.pos[0, 0] == pytest.approx([2.141421, 2.141421], abs=1e-6)
    assert reward == pytest.approx(-0.02)
    cfg = RelayConfig(n_agents=1, directional=True)
    engine = RelayEngine(cfg, 1)
    engine.reset(
        initial_state_from_dict(cfg, {"R": 4.0, "agent_pos": [[2.0, 2.0]], "agent_phi": [0.0]})
    )
    result = engine.step(np.array([[[0.6, 0.0]]]), np.array([[1.0]]))
    assert engine.pos[0, 0] == pytest.approx([2.2, 2.0])
    assert engine.phi[0, 0] == pytest.approx(math.pi / 8)
    # cost = 0.5 * 0.04 + 0.1 * (pi/8)^2 = 0.02 + 0.01542126
    assert result.cost[0] == pytest.approx(0.03542126, abs=1e-8)
    assert engine.path_length[0] == pytest.approx(0.2)


def test_discrete_action_table():
    # m = 3: angle 2 pi * 2 / 8 = pi/2 -> dp = (0, 0.2). Directional index 3 m + n = 5:
    # m = 1 (angle 0, dp = (0.2, 0)), n = 2 (+pi/8).
    env = RelayEnv(n_agents=1, action_type="discrete")
    env.reset(options={"state": {"R": 4.0, "agent_pos": [[2.0, 2.0]]}})
    env.step(np.array([3]))
    assert env.engine.pos[0, 0] == pytest.approx([2.0, 2.2])
    env = RelayEnv(n_agents=1, directional=True, action_type="discrete")
    env.reset(options={"state": {"R": 4.0, "agent_pos": [[2.0, 2.0]], "agent_phi": [1.0]}})
    env.step(np.array([5]))
    assert env.engine.pos[0, 0] == pytest.approx([2.2, 2.0])
    assert env.engine.phi[0, 0] == pytest.approx(1.0 + math.pi / 8)


def test_truncation_and_absorbing_end():
    # K = 1, R = 5, passive drone far away: never delivered; truncated at T_max = 58 with
    # V = 0 (no cost) and T_del = T_max.
    env = RelayEnv(n_agents=1)
    env.reset(options={"state": {"R": 5.0, "agent_pos": [[2.5, 3.0]]}})
    rewards, _, info = play(env, [np.zeros((1, 2), dtype=np.float32)] * 100)
    assert len(rewards) == 58 == env.max_steps
    budget = table_budget_by_hand(5.0, *BUDGET_TABLE[1])
    expected = {"success": False, "T_del": 58, "D_tot": 0.0, "V": 0.0, "budget": budget}
    assert info["episode_metrics"] == pytest.approx(expected)
    # the engine's absorbing end: stepping an ended game changes nothing and pays nothing
    engine = env.engine
    pos = engine.pos.copy()
    result = engine.step(np.full((1, 1, 2), 0.1))
    assert result.reward[0] == 0.0 and np.array_equal(engine.pos, pos)


def test_delivered_game_is_absorbing():
    # After delivery w goes 1 -> 2 and nothing moves any more.
    cfg = RelayConfig(n_agents=1)
    engine = RelayEngine(cfg, 1)
    engine.reset(initial_state_from_dict(cfg, {"R": 1.0, "agent_pos": [[3.0, 3.0]]}))
    engine.step(np.zeros((1, 1, 2)))
    assert engine.w[0] == 1
    result = engine.step(np.full((1, 1, 2), 0.1))
    assert engine.w[0] == 2 and result.reward[0] == 0.0
    assert engine.pos[0, 0].tolist() == [3.0, 3.0]


@pytest.mark.parametrize(
    "factor, expected", [(1.0, [39, 52, 65, 78, 91]), (1.5, [58, 78, 97, 117, 136])]
)
def test_horizon_table(factor, expected):
    assert [horizon(k, 1.0, 0.2, factor) for k in (1, 3, 5, 7, 9)] == expected


def test_horizon_exact_integer_is_not_rounded_up():
    # K = 2, C_time = 1: (1.1 * 6 + 2) / 0.2 + 2 = 43 + 2 = 45 exactly.
    assert horizon(2, 1.0, 0.2, 1.0) == 45


def test_budget_check_values():
    from relay_gym.core.budget import table_budget

    assert float(table_budget(1.0, 1)) == pytest.approx(0.6979, abs=5e-5)
    assert float(table_budget(5.0, 1)) == pytest.approx(1.8606, abs=5e-5)
    assert float(table_budget(9.0, 9)) == pytest.approx(13.7359, abs=5e-5)


def test_link_success_table_of_a_still_chain():
    # Isotropic, no jammer: a link succeeds iff its length is <= R_com = 1 (gain 1, SINR_0 = 1).
    # K = 2, R = 2.5, drones at (0.9, 0) and (1.8, 0). Transmitters: sender (0, 0), drone 0,
    # drone 1; receivers: drone 0, drone 1, the receiver (2.5, 0). Lengths:
    #   sender:  0.9 (yes), 1.8 (no), 2.5 (no)
    #   drone 0: 0   (yes), 0.9 (yes), 1.6 (no)
    #   drone 1: 0.9 (yes), 0   (yes), 0.7 (yes)
    # The set view and the exchange bonus read this same table (RelayEngine.link_success).
    config = RelayConfig(n_agents=2)
    engine = RelayEngine(config, 1)
    state = {"R": 2.5, "agent_pos": [[0.9, 0.0], [1.8, 0.0]]}
    engine.reset(initial_state_from_dict(config, state))
    expected = [[True, False, False], [True, True, False], [True, True, True]]
    assert engine.link_success()[0].tolist() == expected
