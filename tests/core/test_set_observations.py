"""The set observation and the set state on hand-built states (SPEC.md, "Observations" and
"Communication").

Every expected vector is worked out by hand in the comments: dp_x = p_x - p_k, sender at (0, 0),
receiver at (R, 0), a link succeeds when SINR = g / (d^2 (1 + C_jam / d_j^2)) >= 1 (1 - 1e-9),
d_j measured from the receiving end; the L = 2 gain is 2 |cos(pi sin(theta) / 2)| for
|theta| <= pi/2, else 0.
"""

from __future__ import annotations

import numpy as np
import pytest

from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import InitialStates, initial_state_from_dict
from relay_gym.core.observation_spec import ObservationSpec
from relay_gym.core.observations import (
    ALL_OBSERVATION_KINDS,
    agent_observations,
    observation_names,
    observation_size,
    set_entity_size,
    set_observation_names,
    set_observation_rows,
    set_observations,
    set_own_names,
    set_own_size,
    set_state,
    split_set_rows,
)
from tests.helpers import scattered_engine


def engine_at(config: RelayConfig, states: list[dict], holds: list[list[bool]]) -> RelayEngine:
    engine = RelayEngine(config, len(states))
    engine.reset(InitialStates.concatenate([initial_state_from_dict(config, s) for s in states]))
    engine.holds[:] = np.array(holds, dtype=bool)
    return engine


def test_iso_k3_by_hand() -> None:
    # R = 4, p0 = (2, 0), p1 = (1, 0), p2 = (3, 0); drone 1 holds the message
    cfg = RelayConfig(n_agents=3)
    state = {"R": 4.0, "agent_pos": [[2.0, 0.0], [1.0, 0.0], [3.0, 0.0]]}
    own, ents = set_observations(engine_at(cfg, [state], [[False, True, False]]))
    assert own.shape == (1, 3, 7) and ents.shape == (1, 3, 2, 6)
    assert own.dtype == ents.dtype == np.float32
    # own: dp_s, dp_r, b, link s->k (|p_k| <= 1), link k->r (|R - x_k| <= 1)
    np.testing.assert_allclose(
        own[0],
        [
            [-2, 0, 2, 0, 0, 0, 0],  # drone 0 at (2, 0): 2 from both bases
            [-1, 0, 3, 0, 1, 1, 0],  # drone 1 at (1, 0): exactly R_com from s (edge counts)
            [-3, 0, 1, 0, 0, 0, 1],  # drone 2 at (3, 0): exactly R_com from r
        ],
        atol=1e-6,
    )
    # entities in ascending index: dp_i, b_i, |dp_i|, link i->k, link k->i
    np.testing.assert_allclose(
        ents[0],
        [
            [[-1, 0, 1, 1, 1, 1], [1, 0, 0, 1, 1, 1]],  # drone 0 sees drones 1, 2 (both at 1)
            [[1, 0, 0, 1, 1, 1], [2, 0, 0, 2, 0, 0]],  # drone 1 sees 0 (at 1), 2 (at 2)
            [[-1, 0, 0, 1, 1, 1], [-2, 0, 1, 2, 0, 0]],  # drone 2 sees 0 (at 1), 1 (at 2)
        ],
        atol=1e-6,
    )


def test_directional_links_are_one_way() -> None:
    # R = 3.5, p0 = (1, 0) phi0 = 0.3, p1 = (2.2, 0) phi1 = 0; drone 0 holds the message.
    # 0 -> 1: theta = -0.3, g = 2 cos(pi sin(0.3) / 2) = 1.788, d^2 = 1.44: SINR 1.24, link.
    # 1 -> 0: theta = pi (behind the array): g = 0, no link.
    # s -> 0: isotropic, d = 1: link (edge). 0 -> r: d = 2.5, g <= 2: no link.
    # 1 -> r: theta = 0, g = 2, d^2 = 1.69: SINR 1.18, link. s -> 1: d = 2.2, no link.
    cfg = RelayConfig(n_agents=2, directional=True)
    state = {"R": 3.5, "agent_pos": [[1.0, 0.0], [2.2, 0.0]], "agent_phi": [0.3, 0.0]}
    own, ents = set_observations(engine_at(cfg, [state], [[True, False]]))
    c, s = np.cos(0.3), np.sin(0.3)  # 0.955336, 0.295520
    # own: dp_s, dp_r, cos, sin, b, link s->k, link k->r
    np.testing.assert_allclose(own[0, 0], [-1, 0, 2.5, 0, c, s, 1, 1, 0], atol=1e-6)
    np.testing.assert_allclose(own[0, 1], [-2.2, 0, 1.3, 0, 1, 0, 0, 0, 1], atol=1e-6)
    # entity: dp_i, cos_i, sin_i, b_i, |dp_i|, link i->k, link k->i
    np.testing.assert_allclose(ents[0, 0, 0], [1.2, 0, 1, 0, 0, 1.2, 0, 1], atol=1e-6)
    np.testing.assert_allclose(ents[0, 1, 0], [-1.2, 0, c, s, 1, 1.2, 1, 0], atol=1e-6)


def test_jammer_makes_links_one_way() -> None:
    # R = 3, p0 = (1, 0), p1 = (1.5, 0), jammer at (2, 0) moving (0, 0.1), C_jam = 3.
    # 0 -> 1: d^2 = 0.25, receiver 1 has d_j^2 = 0.25: SINR = 1 / (0.25 * 13) = 0.31, no link.
    # 1 -> 0: d^2 = 0.25, receiver 0 has d_j^2 = 1: SINR = 1 / (0.25 * 4) = 1, link (edge).
    # s -> 0: 1 / (1 * 4); s -> 1: 1 / (2.25 * 13); 0 -> r: 1 / (4 * 4); 1 -> r: 1 / (2.25 * 4).
    cfg = RelayConfig(n_agents=2, jammer=True)
    state = {
        "R": 3.0,
        "agent_pos": [[1.0, 0.0], [1.5, 0.0]],
        "jammer_pos": [2.0, 0.0],
        "jammer_vel": [0.0, 0.1],
    }
    own, ents = set_observations(engine_at(cfg, [state], [[False, False]]))
    # own: dp_s, dp_r, dp_jam, v_jam, b, link s->k, link k->r
    np.testing.assert_allclose(own[0, 0], [-1, 0, 2, 0, 1, 0, 0, 0.1, 0, 0, 0], atol=1e-6)
    np.testing.assert_allclose(own[0, 1], [-1.5, 0, 1.5, 0, 0.5, 0, 0, 0.1, 0, 0, 0], atol=1e-6)
    np.testing.assert_allclose(ents[0, 0, 0], [0.5, 0, 0, 0.5, 1, 0], atol=1e-6)
    np.testing.assert_allclose(ents[0, 1, 0], [-0.5, 0, 0, 0.5, 0, 1], atol=1e-6)


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_permuting_other_drones_permutes_entities_only(scenario: str) -> None:
    K = 5
    cfg = RelayConfig.for_scenario(scenario, n_agents=K)
    a = scattered_engine(cfg, 4, seed=1)
    b = scattered_engine(cfg, 4, seed=1)
    perm = np.array([0, 3, 1, 4, 2])  # drone 0 kept; new drone j is old drone perm[j]
    b.pos[:] = a.pos[:, perm]
    b.phi[:] = a.phi[:, perm]
    b.holds[:] = a.holds[:, perm]
    own_a, ents_a = set_observations(a)
    own_b, ents_b = set_observations(b)
    # drone 0's own features are unchanged; its entities are old drones perm[1..4] in that order
    np.testing.assert_array_equal(own_b[:, 0], own_a[:, 0])
    np.testing.assert_array_equal(ents_b[:, 0], ents_a[:, 0][:, perm[1:] - 1])
    # every renumbered drone has the same own features and the same set of entities
    np.testing.assert_array_equal(own_b, own_a[:, perm])
    for g in range(4):
        for j in range(K):
            rows_b = sorted(map(tuple, ents_b[g, j].tolist()))
            rows_a = sorted(map(tuple, ents_a[g, perm[j]].tolist()))
            assert rows_b == rows_a


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_sizes_do_not_depend_on_k(scenario: str) -> None:
    for K in (1, 2, 4, 9):
        cfg = RelayConfig.for_scenario(scenario, n_agents=K)
        # by hand: own 7 + 4 jammer + 2 directional; entity 6 + 2 directional
        own_dim = 7 + 4 * cfg.jammer + 2 * cfg.directional
        ent_dim = 6 + 2 * cfg.directional
        assert (set_own_size(cfg), set_entity_size(cfg)) == (own_dim, ent_dim)
        assert observation_size(cfg, "set") == own_dim + (K - 1) * ent_dim
        engine = scattered_engine(cfg, 3, seed=K)
        own, ents = set_observations(engine)
        assert own.shape == (3, K, own_dim) and ents.shape == (3, K, K - 1, ent_dim)
        rows = agent_observations(engine, "set")
        assert rows.shape == (3, K, own_dim + (K - 1) * ent_dim)
        o, e = split_set_rows(rows, own_dim, ent_dim)
        np.testing.assert_array_equal(o, own)
        np.testing.assert_array_equal(e, ents)
        for k in range(K):
            names = observation_names(cfg, "set", k)
            assert len(names) == len(set(names)) == rows.shape[-1]


def test_names_and_subset() -> None:
    cfg = RelayConfig(n_agents=3, directional=True, jammer=True)
    assert set_own_names(cfg) == [
        "sender.dx", "sender.dy", "receiver.dx", "receiver.dy",
        "jammer.dx", "jammer.dy", "jammer.vx", "jammer.vy", "self.cos_phi", "self.sin_phi",
        "self.has_message", "self.link_from_sender", "self.link_to_receiver",
    ]  # fmt: skip
    names = set_observation_names(cfg, 1)
    assert names[13:15] == ["drone_0.dx", "drone_0.dy"]
    assert names[21:23] == ["drone_2.dx", "drone_2.dy"]
    assert names[-1] == "drone_2.link_from_self"
    assert "set" in ALL_OBSERVATION_KINDS
    engine = scattered_engine(cfg, 3, seed=7)
    sub = set_observation_rows(engine, np.array([2]))
    np.testing.assert_array_equal(sub[0], set_observation_rows(engine)[2])


def test_single_drone_has_an_empty_set() -> None:
    cfg = RelayConfig(n_agents=1)
    own, ents = set_observations(engine_at(cfg, [{"R": 2.0, "agent_pos": [[0.5, 0.5]]}], [[True]]))
    # dp_s (-0.5, -0.5), dp_r (1.5, -0.5), b 1, s -> 0 at 0.707 (link), 0 -> r at 1.58 (none)
    np.testing.assert_allclose(own[0, 0], [-0.5, -0.5, 1.5, -0.5, 1, 1, 0], atol=1e-6)
    assert ents.shape == (1, 1, 0, 6)


def test_set_state_by_hand() -> None:
    # dir-jam, K = 2: R = 3, p0 = (1, 0) phi pi/2, p1 = (1, 2) phi pi, jammer (1.5, 1) v (0.1, 0)
    cfg = RelayConfig(n_agents=2, directional=True, jammer=True)
    state = {
        "R": 3.0,
        "agent_pos": [[1.0, 0.0], [1.0, 2.0]],
        "agent_phi": [np.pi / 2, np.pi],
        "jammer_pos": [1.5, 1.0],
        "jammer_vel": [0.1, 0.0],
    }
    glob, drones = set_state(engine_at(cfg, [state], [[True, False]]))
    np.testing.assert_allclose(glob[0], [3, 1.5, 1, 0.1, 0], atol=1e-6)
    np.testing.assert_allclose(drones[0], [[1, 0, 0, 1, 1], [1, 2, -1, 0, 0]], atol=1e-6)


def test_views_carry_the_set_kind() -> None:
    from relay_gym import parallel_env, slot_vec_env

    spec = ObservationSpec("agent", "set", False, "discrete")
    cfg = RelayConfig(n_agents=4)
    assert spec.team_size_invariant and spec.set_dims(cfg) == (7, 6)
    assert spec.size(cfg) == 7 + 3 * 6
    env = parallel_env(n_agents=4, observation="set")
    obs, _ = env.reset(seed=0)
    assert obs["drone_0"].shape == (25,)
    venv = slot_vec_env(2, n_agents=3, observation="set", seed=0)
    assert venv.reset().shape == (6, 7 + 2 * 6)
    with pytest.raises(ValueError, match="not 'set'"):
        ObservationSpec("agent", "local").set_dims(cfg)
