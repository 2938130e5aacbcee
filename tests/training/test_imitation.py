"""The baseline warm start of SB3 models (relay_gym.training.sb3_train.imitate over
relay_gym.training.warm_start): demonstrations and pretraining."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from relay_gym.baseline import BaselinePolicy
from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.core.observation_spec import ObservationSpec
from relay_gym.core.rollout import rollout
from relay_gym.training.warm_start import demonstrations, discrete_actions


def baseline_demonstrations(cfg, spec, n_states, seed, expert="baseline"):  # noqa: ANN001, ANN201
    """The slot view's demonstrations (what relay-train's SB3 warm start fits): one row per
    (drone, step)."""
    return demonstrations(cfg, n_states, seed, expert, lambda e, a: {"obs": spec.observe(e, a)},
                          spec.action_type, per_drone=True)  # fmt: skip


def test_discrete_actions_by_hand() -> None:
    iso = RelayConfig(n_agents=1)
    # SPEC.md: m = 0 stays, m >= 1 moves at angle 2 pi (m - 1) / 8
    a = np.array([[[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.3, 0.0], [0.7, -0.7], [-0.6, -0.61]]])
    assert discrete_actions(iso, a).tolist() == [[1, 3, 5, 0, 8, 6]]
    dirc = RelayConfig(n_agents=1, directional=True)
    # 3 m + n, antenna n = 0, 1, 2 for -sigma_phi, 0, +sigma_phi
    b = np.array([[[1.0, 0.0, 0.9], [0.0, 0.0, -0.5], [0.0, -1.0, 0.1]]])
    assert discrete_actions(dirc, b).tolist() == [[3 * 1 + 2, 0 * 3 + 0, 3 * 7 + 1]]


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_demonstrations_are_the_baseline_episodes(action_type: str) -> None:
    cfg = RelayConfig(n_agents=2, jammer=True, horizon_factor=1.0)
    spec = ObservationSpec("slot", "local", True, action_type)
    demos = baseline_demonstrations(cfg, spec, 6, seed=5)
    states = sample_initial_states(cfg, 6, np.random.default_rng(5))  # what seed=5 draws
    played = rollout(BaselinePolicy(cfg), cfg, states)
    # one row per drone and step of every game until its end: K * sum of the episode lengths
    assert len(demos) == 2 * int(played["T_del"].sum())
    assert demos.inputs["obs"].shape == (len(demos), spec.size(cfg))
    # the first rows (step 0, both drones of each game) carry the return of the whole episode,
    # which SPEC.md makes equal to V
    first = demos.returns[: 2 * 6].reshape(6, 2).numpy()
    np.testing.assert_allclose(first[:, 0], played["V"], rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(first[:, 0], first[:, 1])
    if action_type == "continuous":
        assert demos.actions.shape == (len(demos), 2) and demos.actions.abs().max() <= 1.0
    else:
        assert demos.actions.dtype == torch.int64 and set(demos.actions.tolist()) <= set(range(9))


def test_pretraining_moves_the_policy_to_the_demonstrations() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from relay_gym.envs.sb3_vec_env import slot_vec_env

    cfg = RelayConfig(n_agents=1, horizon_factor=1.0)
    venv = slot_vec_env(4, config=cfg, action_type="discrete", seed=0)
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=32, device="cpu", seed=0,
                policy_kwargs={"net_arch": [32]})  # fmt: skip
    from relay_gym.training.sb3_train import imitate
    from relay_gym.training.settings import RunSettings, WarmStartSettings

    demos = baseline_demonstrations(cfg, venv.observation_spec, 30, seed=1)
    obs, expert = demos.inputs["obs"].numpy(), demos.actions.numpy()
    before = (model.predict(obs, deterministic=True)[0] == expert).mean()
    settings = RunSettings(algo="ppo", agents=1, action_type="discrete")
    ws = WarmStartSettings(n_states=30, epochs=150, batch_size=256)
    rows, history = imitate(model, venv, cfg, settings, ws, seed=1)  # the same 30 states
    after = (model.predict(obs, deterministic=True)[0] == expert).mean()
    # 9 actions: an untrained policy agrees about 1/9 of the time; imitation makes it most
    assert rows == len(demos) and len(history) == 150
    assert after > 0.7 > before
    assert history[-1]["actor"] < np.log(9)


def test_planner_demonstrations_carry_the_planner_episodes() -> None:
    from relay_gym.planner import PlannerPolicy

    cfg = RelayConfig(n_agents=2, directional=True, horizon_factor=1.0)
    spec = ObservationSpec("slot", "maddpg", False, "continuous")
    demos = baseline_demonstrations(cfg, spec, 4, seed=9, expert="planner")
    states = sample_initial_states(cfg, 4, np.random.default_rng(9))
    played = rollout(PlannerPolicy(cfg), cfg, states)
    assert len(demos) == 2 * int(played["T_del"].sum())
    # step 0's return is the episode's V (SPEC.md), here the planner's
    np.testing.assert_allclose(demos.returns[:8:2].numpy(), played["V"], rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="expert"):
        baseline_demonstrations(cfg, spec, 4, seed=9, expert="oracle")
