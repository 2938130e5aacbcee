"""The baseline does not move (or turn) where standing still already relays the message.

Hand computations from SPEC.md's step rule (links after the moves, one hop per step).
"""

import math

import numpy as np
import pytest

from relay_gym.baseline import BaselinePolicy
from relay_gym.core.budget import BUDGET_TABLE
from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import InitialStates, initial_state_from_dict
from relay_gym.core.rollout import rollout
from tests.helpers import GAMMA, table_budget_by_hand


def _play(config: RelayConfig, *states: dict) -> dict:
    batch = InitialStates.concatenate([initial_state_from_dict(config, s) for s in states])
    return rollout(BaselinePolicy(config), config, batch)


def test_single_drone_in_range_of_both_bases_stays():
    # K = 1, R = 2, drone at (1, 0): 1 from the sender and 1 from the receiver.
    # Step 0: it hears the sender; step 1: it reaches the receiver. Standing still: T = 2,
    # D_tot = 0 and V = gamma^2 budget(2; 1), with budget(2; 1) = 4a + 2b + c (K = 1 row).
    m = _play(RelayConfig(n_agents=1), {"R": 2.0, "agent_pos": [[1.0, 0.0]]})
    assert m["T_del"].tolist() == [2] and m["D_tot"].tolist() == [0.0]
    budget = table_budget_by_hand(2.0, *BUDGET_TABLE[1])
    assert m["V"][0] == pytest.approx(GAMMA**2 * budget, abs=1e-12)


def test_chain_in_place_stays():
    # K = 2, R = 2.5, drones at (0.9, 0) and (1.8, 0): sender -> 0 (step 0), 0 -> 1 at 0.9
    # (step 1), 1 -> r at 0.7 (step 2): T = 3 with nobody moving.
    m = _play(RelayConfig(n_agents=2), {"R": 2.5, "agent_pos": [[0.9, 0.0], [1.8, 0.0]]})
    assert m["T_del"].tolist() == [3] and m["D_tot"].tolist() == [0.0]


def test_directional_drone_already_facing_the_receiver_does_not_turn():
    # K = 1 directional, R = 1.9, drone at (0.9, 0) facing phi = 0.3 rad off the receiver's
    # direction: g = 2 cos(pi sin(0.3) / 2) = 2 cos(0.4642) = 1.788 >= d^2 = 1, so the link to r
    # (d = 1) holds without turning: T = 2, no motion and no steering cost: V = gamma^2 budget.
    cfg = RelayConfig(n_agents=1, directional=True)
    m = _play(cfg, {"R": 1.9, "agent_pos": [[0.9, 0.0]], "agent_phi": [0.3]})
    budget = table_budget_by_hand(1.9, *BUDGET_TABLE[1])
    assert m["T_del"].tolist() == [2]
    assert m["V"][0] == pytest.approx(GAMMA**2 * budget, abs=1e-12)
    assert 2 * math.cos(math.pi * math.sin(0.3) / 2) > 1.0  # the premise of this state


def test_drone_facing_away_still_turns_and_delivers():
    # Same state facing pi (away from r): the gain towards r is 0, so it must turn; it still
    # delivers within T_max and pays steering (V below gamma^2 budget).
    cfg = RelayConfig(n_agents=1, directional=True)
    m = _play(cfg, {"R": 1.9, "agent_pos": [[0.9, 0.0]], "agent_phi": [math.pi]})
    budget = table_budget_by_hand(1.9, *BUDGET_TABLE[1])
    assert m["success"].all() and m["T_del"][0] > 2
    assert m["V"][0] < GAMMA**2 * budget
    assert np.isfinite(m["V"]).all()
