"""Actor diagnostics (relay_gym.training.actor_diagnostics): entropy, P(stay) and state
dependence, against numbers worked out by hand."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from relay_gym.core.config import RelayConfig
from relay_gym.evaluation.states import sample_states
from relay_gym.training.actor_diagnostics import (
    ActionDistribution,
    diagnostics_of,
    policy_diagnostics,
    stay_actions,
)

ISO = RelayConfig(n_agents=2)
DIR = RelayConfig(n_agents=2, directional=True)


def test_uniform_policy_is_state_independent_with_maximal_entropy():
    d = diagnostics_of(ActionDistribution(probs=np.full((5, 9), 1 / 9)), ISO)
    assert d["entropy"] == pytest.approx(math.log(9), abs=1e-12)  # 2.1972
    assert d["p_stay_mean"] == pytest.approx(1 / 9, abs=1e-12)
    assert d["p_stay_std"] == pytest.approx(0.0, abs=1e-12)
    assert d["state_dependence"] == pytest.approx(0.0, abs=1e-12)


def test_directional_stay_is_motion_zero_with_any_antenna_turn():
    assert stay_actions(DIR).tolist() == [0, 1, 2] and stay_actions(ISO).tolist() == [0]
    d = diagnostics_of(ActionDistribution(probs=np.full((3, 27), 1 / 27)), DIR)
    assert d["p_stay_mean"] == pytest.approx(3 / 27, abs=1e-12)
    assert d["entropy"] == pytest.approx(math.log(27), abs=1e-12)


def test_two_opposite_deterministic_rows():
    # row 0 always stays, row 1 always takes motion 1: mean distribution (1/2, 1/2, 0, ...);
    # each row is 1/2 away from it in total variation; P(stay) is 1 and 0: mean 1/2, std 1/2
    probs = np.zeros((2, 9))
    probs[0, 0] = probs[1, 1] = 1.0
    d = diagnostics_of(ActionDistribution(probs=probs), ISO)
    assert d["entropy"] == pytest.approx(0.0, abs=1e-12)
    assert d["state_dependence"] == pytest.approx(0.5, abs=1e-12)
    assert d["p_stay_mean"] == pytest.approx(0.5, abs=1e-12)
    assert d["p_stay_std"] == pytest.approx(0.5, abs=1e-12)


def test_gaussian_entropy_and_spread_of_the_mean_action():
    # unit standard deviation in 2 dimensions: entropy 2 * 0.5 * ln(2 pi e) = ln(2 pi e) = 2.8379;
    # means (0.2, 0) and (-0.2, 0): standard deviations 0.2 and 0 over rows, their mean 0.1
    dist = ActionDistribution(mean=np.array([[0.2, 0.0], [-0.2, 0.0]]), log_std=np.zeros((2, 2)))
    d = diagnostics_of(dist, ISO)
    assert d["entropy"] == pytest.approx(math.log(2 * math.pi * math.e), abs=1e-12)
    assert d["state_dependence"] == pytest.approx(0.1, abs=1e-12)
    assert "p_stay_mean" not in d
    assert "entropy" not in diagnostics_of(ActionDistribution(mean=dist.mean), ISO)


def test_an_untrained_sb3_ppo_is_near_uniform():
    # SB3 initialises PPO's action head with gain 0.01: logits near 0, so nearly uniform over
    # the 9 isotropic actions whatever the state
    from stable_baselines3 import PPO

    from relay_gym import slot_vec_env

    cfg = RelayConfig(n_agents=3)
    venv = slot_vec_env(2, config=cfg, action_type="discrete", seed=0)
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=16, device="cpu", seed=0)
    policy = SimpleNamespace(model=model, spec=venv.observation_spec)
    d = policy_diagnostics(policy, cfg, sample_states(cfg, 20, 5))
    assert d["entropy"] == pytest.approx(math.log(9), abs=0.02)
    assert d["p_stay_mean"] == pytest.approx(1 / 9, abs=0.02)
    assert d["state_dependence"] < 0.05


MODELS = Path(__file__).resolve().parents[2] / "models"
# the collapsed K = 9 model (0 % success), kept as a test input since models/ ships no failing model
FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def test_the_shipped_collapsed_mappo_is_seen_as_state_independent():
    # measured independently when the K = 9 model was found not to learn: it puts probability
    # 0.50 +- 0.03 on "stay" in every state; the K = 3 model delivers (its P(stay) depends on
    # the state)
    from relay_gym.models.torch_actor import load_torch_policy

    result = {}
    for K in (9, 3):
        cfg = RelayConfig(n_agents=K)
        path = FIXTURES / "mappo_iso_K9_collapsed.pt" if K == 9 else MODELS / "mappo_iso_K3.pt"
        policy = load_torch_policy(path, cfg)
        result[K] = policy_diagnostics(policy, cfg, sample_states(cfg, 200, 4242))
    assert result[9]["p_stay_mean"] == pytest.approx(0.50, abs=0.04)
    assert result[9]["p_stay_std"] < 0.05
    assert result[3]["p_stay_std"] > 0.1
    assert result[3]["state_dependence"] > 5 * result[9]["state_dependence"]
