"""Observation layouts on hand-built states (SPEC.md, "Observations").

Every expected vector below is worked out by hand from SPEC.md: dp_x = p_x - p_k, the sender at
(0, 0), the receiver at (R, 0); other drones in ascending distance from k, ties by index; the
MADDPG cyclic shift with 1-based k as in SPEC.md (translated to 0-based drones in the comments).
"""

from __future__ import annotations

import numpy as np
import pytest

from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import InitialStates, initial_state_from_dict
from relay_gym.core.observations import (
    OBSERVATION_KINDS,
    agent_observations,
    global_state,
    global_state_names,
    local_observation_names,
    local_observations,
    maddpg_observation_names,
    maddpg_observations,
    observation_names,
    observation_size,
)


def engine_at(config: RelayConfig, states: list[dict], holds: list[list[bool]]) -> RelayEngine:
    """An engine whose games start at ``states`` with the message flags ``holds`` set."""
    engine = RelayEngine(config, len(states))
    engine.reset(InitialStates.concatenate([initial_state_from_dict(config, s) for s in states]))
    engine.holds[:] = np.array(holds, dtype=bool)
    return engine


ISO3 = RelayConfig(n_agents=3)
# Game A: R = 4, p0 = (2, 0), p1 = (1, 0), p2 = (3, 0); only drone 1 holds the message.
#   From drone 0 both others are 1 away: a tie, broken by index (drone 1, then drone 2).
# Game B: R = 5, p0 = (2, 1), p1 = (4, 1), p2 = (2.5, 1); nobody holds it.
#   From drone 0: drone 2 (0.5) before drone 1 (2): distance wins over index.
GAME_A = {"R": 4.0, "agent_pos": [[2.0, 0.0], [1.0, 0.0], [3.0, 0.0]]}
GAME_B = {"R": 5.0, "agent_pos": [[2.0, 1.0], [4.0, 1.0], [2.5, 1.0]]}
HOLDS_AB = [[False, True, False], [False, False, False]]


def test_local_iso_order_by_distance_ties_by_index() -> None:
    engine = engine_at(ISO3, [GAME_A, GAME_B], HOLDS_AB)
    obs = local_observations(engine)
    assert obs.shape == (2, 3, 11) and obs.dtype == np.float32
    # layout: dp_s, dp_r, b_k, then (dp_i, b_i) for the nearest, then the second nearest
    expected_a = [
        # drone 0 at (2, 0): s (-2, 0), r (2, 0), b 0; tie at distance 1: drone 1 (-1, 0) b 1,
        # then drone 2 (1, 0) b 0
        [-2, 0, 2, 0, 0, -1, 0, 1, 1, 0, 0],
        # drone 1 at (1, 0): s (-1, 0), r (3, 0), b 1; drone 0 (1, 0) at 1, drone 2 (2, 0) at 2
        [-1, 0, 3, 0, 1, 1, 0, 0, 2, 0, 0],
        # drone 2 at (3, 0): s (-3, 0), r (1, 0), b 0; drone 0 (-1, 0) at 1, drone 1 (-2, 0) at 2
        [-3, 0, 1, 0, 0, -1, 0, 0, -2, 0, 1],
    ]
    expected_b = [
        # drone 0 at (2, 1): s (-2, -1), r (3, -1); drone 2 (0.5, 0) at 0.5, drone 1 (2, 0) at 2
        [-2, -1, 3, -1, 0, 0.5, 0, 0, 2, 0, 0],
        # drone 1 at (4, 1): s (-4, -1), r (1, -1); drone 2 (-1.5, 0) at 1.5, drone 0 (-2, 0) at 2
        [-4, -1, 1, -1, 0, -1.5, 0, 0, -2, 0, 0],
        # drone 2 at (2.5, 1): s (-2.5, -1), r (2.5, -1); drone 0 (-0.5, 0), drone 1 (1.5, 0)
        [-2.5, -1, 2.5, -1, 0, -0.5, 0, 0, 1.5, 0, 0],
    ]
    np.testing.assert_allclose(obs[0], expected_a, atol=1e-6)
    np.testing.assert_allclose(obs[1], expected_b, atol=1e-6)


def test_local_tie_broken_by_index_not_by_position_order() -> None:
    # drone 0 at (2, 0); drone 1 at (3, 0) and drone 2 at (1, 0) are both 1 away: drone 1 first
    # even though drone 2 is to the left (a lexicographic sort on positions would swap them)
    state = {"R": 4.0, "agent_pos": [[2.0, 0.0], [3.0, 0.0], [1.0, 0.0]]}
    obs = local_observations(engine_at(ISO3, [state], [[False, False, True]]))
    # nearest_1 = drone 1: (1, 0), b 0; nearest_2 = drone 2: (-1, 0), b 1
    np.testing.assert_allclose(obs[0, 0, 5:], [1, 0, 0, -1, 0, 1], atol=1e-6)


def test_local_index_subset_matches_rows() -> None:
    engine = engine_at(ISO3, [GAME_A, GAME_B], HOLDS_AB)
    for kind in OBSERVATION_KINDS:
        sub = agent_observations(engine, kind, np.array([1]))
        np.testing.assert_array_equal(sub[0], agent_observations(engine, kind)[1])


# Directional with jammer, K = 2: R = 3, p0 = (1, 0) phi0 = pi/2, p1 = (1, 2) phi1 = pi,
# jammer at (1.5, 1) moving (0.1, 0); drone 0 holds the message.
DIRJAM2 = RelayConfig(n_agents=2, directional=True, jammer=True)
STATE_DJ = {
    "R": 3.0,
    "agent_pos": [[1.0, 0.0], [1.0, 2.0]],
    "agent_phi": [np.pi / 2, np.pi],
    "jammer_pos": [1.5, 1.0],
    "jammer_vel": [0.1, 0.0],
}


def test_local_dir_jam_fields() -> None:
    obs = local_observations(engine_at(DIRJAM2, [STATE_DJ], [[True, False]]))
    # drone 0: s (-1, 0), r (2, 0), jammer (0.5, 1), v_jam (0.1, 0), cos/sin(pi/2) = (0, 1),
    # b 1; drone 1: (0, 2), cos/sin(pi) = (-1, 0), b 0
    np.testing.assert_allclose(
        obs[0, 0], [-1, 0, 2, 0, 0.5, 1, 0.1, 0, 0, 1, 1, 0, 2, -1, 0, 0], atol=1e-6
    )
    # drone 1 at (1, 2): s (-1, -2), r (2, -2), jammer (0.5, -1), v (0.1, 0), (-1, 0), b 0;
    # drone 0: (0, -2), (0, 1), b 1
    np.testing.assert_allclose(
        obs[0, 1], [-1, -2, 2, -2, 0.5, -1, 0.1, 0, -1, 0, 0, 0, -2, 0, 1, 1], atol=1e-6
    )
    assert local_observation_names(DIRJAM2) == [
        "sender.dx", "sender.dy", "receiver.dx", "receiver.dy",
        "jammer.dx", "jammer.dy", "jammer.vx", "jammer.vy",
        "self.cos_phi", "self.sin_phi", "self.has_message",
        "nearest_1.dx", "nearest_1.dy", "nearest_1.cos_phi", "nearest_1.sin_phi",
        "nearest_1.has_message",
    ]  # fmt: skip


def test_maddpg_iso_cyclic_shift() -> None:
    obs = maddpg_observations(engine_at(ISO3, [GAME_A], HOLDS_AB[:1]))
    assert obs.shape == (1, 3, 11)
    expected = [
        # k = 1 (drone 0): shift((dp2, dp3, dp_s, dp_r); 0) -> drones 1, 2, s, r from (2, 0):
        # (-1, 0), (1, 0), (-2, 0), (2, 0); flags (b1, b2, b3) = (0, 1, 0)
        [-1, 0, 1, 0, -2, 0, 2, 0, 0, 1, 0],
        # k = 2 (drone 1): shift((dp1, dp3, dp_s, dp_r); 1) = (dp3, dp_s, dp_r, dp1) from (1, 0):
        # (2, 0), (-1, 0), (3, 0), (1, 0); flags shift((b1, b2, b3); 1) = (b2, b3, b1) = (1, 0, 0)
        [2, 0, -1, 0, 3, 0, 1, 0, 1, 0, 0],
        # k = 3 (drone 2): shift((dp1, dp2, dp_s, dp_r); 2) = (dp_s, dp_r, dp1, dp2) from (3, 0):
        # (-3, 0), (1, 0), (-1, 0), (-2, 0); flags (b3, b1, b2) = (0, 0, 1)
        [-3, 0, 1, 0, -1, 0, -2, 0, 0, 0, 1],
    ]
    np.testing.assert_allclose(obs[0], expected, atol=1e-6)
    assert maddpg_observation_names(ISO3, 1) == [
        "drone_2.dx", "drone_2.dy", "sender.dx", "sender.dy", "receiver.dx", "receiver.dy",
        "drone_0.dx", "drone_0.dy",
        "drone_1.has_message", "drone_2.has_message", "drone_0.has_message",
    ]  # fmt: skip


def test_maddpg_dir_jam_appended_fields() -> None:
    obs = maddpg_observations(engine_at(DIRJAM2, [STATE_DJ], [[True, False]]))
    # k = 2 (drone 1, at (1, 2)): shift((dp1, dp_s, dp_r); 1) = (dp_s, dp_r, dp1):
    # (-1, -2), (2, -2), (0, -2); flags (b2, b1) = (0, 1); jammer (0.5, -1), v (0.1, 0);
    # antennas in the flags' order: drone 1 (cos pi, sin pi) = (-1, 0), drone 0 (0, 1)
    np.testing.assert_allclose(
        obs[0, 1], [-1, -2, 2, -2, 0, -2, 0, 1, 0.5, -1, 0.1, 0, -1, 0, 0, 1], atol=1e-6
    )
    # k = 1 (drone 0, at (1, 0)): (dp2, dp_s, dp_r) = (0, 2), (-1, 0), (2, 0); flags (1, 0);
    # jammer (0.5, 1), v (0.1, 0); antennas drone 0 (0, 1), drone 1 (-1, 0)
    np.testing.assert_allclose(
        obs[0, 0], [0, 2, -1, 0, 2, 0, 1, 0, 0.5, 1, 0.1, 0, 0, 1, -1, 0], atol=1e-6
    )
    assert maddpg_observation_names(DIRJAM2, 1) == [
        "sender.dx", "sender.dy", "receiver.dx", "receiver.dy", "drone_0.dx", "drone_0.dy",
        "drone_1.has_message", "drone_0.has_message",
        "jammer.dx", "jammer.dy", "jammer.vx", "jammer.vy",
        "drone_1.cos_phi", "drone_1.sin_phi", "drone_0.cos_phi", "drone_0.sin_phi",
    ]  # fmt: skip


def test_global_kind_repeats_the_global_state() -> None:
    engine = engine_at(DIRJAM2, [STATE_DJ], [[True, False]])
    # R, then per drone x, y, cos, sin, b, then the jammer's position and velocity
    expected = [3, 1, 0, 0, 1, 1, 1, 2, -1, 0, 0, 1.5, 1, 0.1, 0]
    np.testing.assert_allclose(global_state(engine)[0], expected, atol=1e-6)
    per_drone = agent_observations(engine, "global")
    assert per_drone.shape == (1, 2, 15)
    np.testing.assert_allclose(per_drone[0], [expected, expected], atol=1e-6)
    assert observation_names(DIRJAM2, "global", 1) == global_state_names(DIRJAM2)


def test_single_drone_local_has_no_others() -> None:
    config = RelayConfig(n_agents=1)
    obs = local_observations(engine_at(config, [{"R": 2.0, "agent_pos": [[0.5, 0.5]]}], [[True]]))
    # s (-0.5, -0.5), r (1.5, -0.5), b 1
    np.testing.assert_allclose(obs[0, 0], [-0.5, -0.5, 1.5, -0.5, 1], atol=1e-6)


@pytest.mark.parametrize("scenario", list(SCENARIOS))
@pytest.mark.parametrize("kind", OBSERVATION_KINDS)
def test_fields_present_exactly_in_their_scenarios(scenario: str, kind: str) -> None:
    K = 4
    config = RelayConfig.for_scenario(scenario, n_agents=K)
    directional, jammer = config.directional, config.jammer
    for agent in range(K):
        names = observation_names(config, kind, agent)
        assert len(names) == len(set(names)) == observation_size(config, kind)
        assert any(n.startswith("jammer.") for n in names) == jammer
        assert any(n.endswith("cos_phi") for n in names) == directional
    # sizes by hand, K = 4: local 4 + 4 jam + 2 dir + 1 + 3 others * (2 + 2 dir + 1);
    # maddpg 2 (K + 1) + K + 4 jam + 2 K dir; global 1 + K (3 + 2 dir) + 4 jam
    size = {
        "local": 5 + 9 + jammer * 4 + directional * (2 + 6),
        "maddpg": 10 + 4 + jammer * 4 + directional * 8,
        "global": 1 + 12 + directional * 8 + jammer * 4,
    }[kind]
    assert observation_size(config, kind) == size
    engine = RelayEngine(config, 2)
    engine.reset(
        InitialStates(
            R=np.array([5.0, 6.0]),
            agent_pos=np.arange(16, dtype=float).reshape(2, K, 2),
            agent_phi=np.zeros((2, K)),
            jammer_pos=np.ones((2, 2)),
            jammer_vel=np.zeros((2, 2)),
        )
    )
    assert agent_observations(engine, kind).shape == (2, K, size)


def test_bad_kind_and_agent_raise() -> None:
    with pytest.raises(ValueError, match="observation: got 'pixels'"):
        observation_size(ISO3, "pixels")
    with pytest.raises(ValueError, match="agent: got 3"):
        observation_names(ISO3, "maddpg", 3)
