"""The set observation in the TorchRL env (issue 19): specs at two K, and the values of
hand-built states worked out from SPEC.md ("Observations", "Communication") and the set table of
relay_gym.core.observations.

By hand: dp_x = p_x - p_k, sender at (0, 0), receiver at (R, 0); a link succeeds when
SINR = g / (d^2 (1 + C_jam / d_j^2)) >= 1 (1 - 1e-9), d_j from the receiving end to the jammer;
the L = 2 gain is 2 |cos(pi sin(theta) / 2)| for |theta| <= pi/2, else 0.
"""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from tensordict import TensorDict  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

from relay_gym.core.config import SCENARIOS, RelayConfig  # noqa: E402
from relay_gym.core.initial_states import initial_state_from_dict  # noqa: E402
from relay_gym.core.observations import set_observation_rows, set_state  # noqa: E402
from relay_gym.envs.torchrl_env import GROUP, RelayTorchEnv  # noqa: E402


def _env_at(config: RelayConfig, state: dict) -> RelayTorchEnv:
    """A one-game discrete-action env whose every reset starts from ``state``."""
    states = initial_state_from_dict(config, state)
    env = RelayTorchEnv(1, config=config, observation="set", action_type="discrete")
    env.initial_states_fn = lambda index: states.subset(np.zeros(len(index), dtype=np.int64))
    return env


def _stay(K: int) -> TensorDict:
    """Every drone stays (discrete motion 0, no turn)."""
    action = TensorDict({"action": torch.zeros(1, K, dtype=torch.int64)}, batch_size=(1, K))
    return TensorDict({GROUP: action}, batch_size=(1,))


@pytest.mark.parametrize("K", [1, 4])
@pytest.mark.parametrize("scenario", ["iso", "dir-jam"])
def test_set_specs_at_two_team_sizes(scenario: str, K: int) -> None:
    cfg = RelayConfig.for_scenario(scenario, n_agents=K)
    # by hand: own 7 (+ 4 jammer + 2 directional); entity 6 (+ 2 directional);
    # set state globals 1 (+ 4 jammer), drone 3 (+ 2 directional); flat row own + (K - 1) entity
    own = 13 if scenario == "dir-jam" else 7
    ent = 8 if scenario == "dir-jam" else 6
    glob = 5 if scenario == "dir-jam" else 1
    drone = 5 if scenario == "dir-jam" else 3
    env = RelayTorchEnv(2, config=cfg, observation="set", action_type="discrete", seed=0)
    spec = env.observation_spec
    assert spec[GROUP, "observation"].shape == (2, K, own + (K - 1) * ent)
    assert spec[GROUP, "own"].shape == (2, K, own)
    assert spec[GROUP, "entities"].shape == (2, K, K - 1, ent)
    assert spec["set_state", "globals"].shape == (2, glob)
    assert spec["set_state", "drones"].shape == (2, K, drone)
    td = env.reset()
    assert td[GROUP, "entities"].shape == (2, K, K - 1, ent)
    assert td["set_state", "drones"].shape == (2, K, drone)
    assert td[GROUP, "own"].dtype == torch.float32
    check_env_specs(env, seed=1)


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_check_env_specs_with_set(scenario: str) -> None:
    cfg = RelayConfig.for_scenario(scenario, n_agents=3)
    check_env_specs(RelayTorchEnv(3, config=cfg, observation="set", seed=0), seed=2)


def test_iso_k3_by_hand_before_and_after_a_step() -> None:
    # R = 4, p0 = (2, 0), p1 = (1, 0), p2 = (3, 0); at the reset nobody holds the message
    cfg = RelayConfig(n_agents=3)
    env = _env_at(cfg, {"R": 4.0, "agent_pos": [[2.0, 0.0], [1.0, 0.0], [3.0, 0.0]]})
    td = env.reset()
    # own: dp_s, dp_r, b, link s->k (|p_k| <= 1), link k->r (|R - x_k| <= 1)
    own = [
        [-2, 0, 2, 0, 0, 0, 0],  # drone 0: 2 from both bases
        [-1, 0, 3, 0, 0, 1, 0],  # drone 1: exactly R_com from s (the edge counts)
        [-3, 0, 1, 0, 0, 0, 1],  # drone 2: exactly R_com from r
    ]
    # entities in ascending index: dp_i, b_i, |dp_i|, link i->k, link k->i
    ents = [
        [[-1, 0, 0, 1, 1, 1], [1, 0, 0, 1, 1, 1]],  # drone 0 sees 1 and 2, both 1 away
        [[1, 0, 0, 1, 1, 1], [2, 0, 0, 2, 0, 0]],  # drone 1 sees 0 (1 away), 2 (2 away)
        [[-1, 0, 0, 1, 1, 1], [-2, 0, 0, 2, 0, 0]],  # drone 2 sees 0 (1 away), 1 (2 away)
    ]
    np.testing.assert_allclose(td[GROUP, "own"][0].numpy(), own, atol=1e-6)
    np.testing.assert_allclose(td[GROUP, "entities"][0].numpy(), ents, atol=1e-6)
    # the flat row: own features, then the two entity blocks
    flat = [own[k] + ents[k][0] + ents[k][1] for k in range(3)]
    np.testing.assert_allclose(td[GROUP, "observation"][0].numpy(), flat, atol=1e-6)
    np.testing.assert_allclose(td["set_state", "globals"][0].numpy(), [4], atol=1e-6)
    np.testing.assert_allclose(
        td["set_state", "drones"][0].numpy(), [[2, 0, 0], [1, 0, 0], [3, 0, 0]], atol=1e-6
    )
    # all stay: the sender reaches drone 1 (distance 1), nobody reaches r (no holder before)
    nxt = env.step(td.update(_stay(3)))["next"]
    assert not nxt["done"].item()
    own[1][4] = 1  # drone 1 now holds the message
    ents[0][0][2] = 1  # drone 0's entity 0 is drone 1
    ents[2][1][2] = 1  # drone 2's entity 1 is drone 1
    np.testing.assert_allclose(nxt[GROUP, "own"][0].numpy(), own, atol=1e-6)
    np.testing.assert_allclose(nxt[GROUP, "entities"][0].numpy(), ents, atol=1e-6)
    np.testing.assert_allclose(
        nxt["set_state", "drones"][0].numpy(), [[2, 0, 0], [1, 0, 1], [3, 0, 0]], atol=1e-6
    )
    # an extra check: the same numbers as the numpy builder the other views use
    np.testing.assert_array_equal(
        nxt[GROUP, "observation"].numpy(), set_observation_rows(env.engine)
    )


def test_dir_jam_k2_by_hand() -> None:
    # R = 3, p0 = (1, 0) phi0 = pi/2, p1 = (1, 2) phi1 = pi, jammer (1.5, 1) moving (0.1, 0).
    # Links, every one 0 for any C_jam > 0:
    #   s -> 0: d = 1, d_j^2 = 0.25 + 1 = 1.25: SINR = 1 / (1 + C_jam / 1.25) < 1.
    #   s -> 1: d^2 = 5: SINR <= 1/5.
    #   0 -> r: the bearing of r is 0, theta = -pi/2: g = 2 |cos(pi sin(-pi/2) / 2)| = 0.
    #   1 -> r: bearing atan2(-2, 2) = -pi/4, theta = wrap(-5 pi/4) = 3 pi/4 > pi/2: g = 0.
    #   0 -> 1: theta = 0, g = 2, d^2 = 4: SINR = 2 / (4 (1 + C_jam / 1.25)) < 1.
    #   1 -> 0: bearing -pi/2, theta = wrap(-3 pi/2) = pi/2: g = 2 cos(pi/2) = 0.
    cfg = RelayConfig.for_scenario("dir-jam", n_agents=2)
    env = _env_at(
        cfg,
        {
            "R": 3.0,
            "agent_pos": [[1.0, 0.0], [1.0, 2.0]],
            "agent_phi": [np.pi / 2, np.pi],
            "jammer_pos": [1.5, 1.0],
            "jammer_vel": [0.1, 0.0],
        },
    )
    td = env.reset()
    # own: dp_s, dp_r, dp_jam, v_jam, cos phi_k, sin phi_k, b_k, link s->k, link k->r
    np.testing.assert_allclose(
        td[GROUP, "own"][0].numpy(),
        [
            [-1, 0, 2, 0, 0.5, 1, 0.1, 0, 0, 1, 0, 0, 0],
            [-1, -2, 2, -2, 0.5, -1, 0.1, 0, -1, 0, 0, 0, 0],
        ],
        atol=1e-6,
    )
    # entity: dp_i, cos phi_i, sin phi_i, b_i, |dp_i|, link i->k, link k->i
    np.testing.assert_allclose(
        td[GROUP, "entities"][0].numpy(),
        [[[0, 2, -1, 0, 0, 2, 0, 0]], [[0, -2, 0, 1, 0, 2, 0, 0]]],
        atol=1e-6,
    )
    # set state: R, jammer x, y, dx, dy; per drone x, y, cos phi, sin phi, b
    np.testing.assert_allclose(
        td["set_state", "globals"][0].numpy(), [3, 1.5, 1, 0.1, 0], atol=1e-6
    )
    np.testing.assert_allclose(
        td["set_state", "drones"][0].numpy(), [[1, 0, 0, 1, 0], [1, 2, -1, 0, 0]], atol=1e-6
    )
    glob, drones = set_state(env.engine)  # extra check: the numpy builder's numbers
    np.testing.assert_array_equal(td["set_state", "drones"].numpy(), drones)
    np.testing.assert_array_equal(td["set_state", "globals"].numpy(), glob)


def test_other_kinds_have_no_set_keys() -> None:
    env = RelayTorchEnv(2, n_agents=3, observation="local", seed=0)
    keys = env.reset().keys(True, True)
    assert (GROUP, "entities") not in keys and ("set_state", "drones") not in keys
    assert (GROUP, "observation") in keys and "state" in keys
