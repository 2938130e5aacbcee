"""The baseline executed in the engine: it delivers in every state, takes over mid-game, and
its single-game form plays the same game as the batched one."""

import math

import numpy as np
import pytest

from relay_gym.baseline import BaselinePolicy
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import InitialStates, sample_initial_states
from relay_gym.core.observations import global_state
from relay_gym.core.rollout import rollout


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_delivers_every_state_within_t_max(scenario):
    # 300 random states for each K = 1..10: 3000 per scenario, each episode played by the engine
    for K in range(1, 11):
        cfg = RelayConfig.for_scenario(scenario, n_agents=K)
        states = sample_initial_states(cfg, 300, np.random.default_rng(100 + K))
        m = rollout(BaselinePolicy(cfg), cfg, states)
        assert m["success"].all(), (scenario, K, np.flatnonzero(~m["success"]))
        assert (m["T_del"] <= cfg.max_steps).all()


def _one_state(pos, R, phi=None):
    pos = np.asarray(pos, float)[None]
    K = pos.shape[1]
    phi = np.zeros((1, K)) if phi is None else np.asarray(phi, float)[None]
    return InitialStates(np.array([R]), pos, phi, np.array([[R / 2, 1e6]]), np.zeros((1, 2)))


def test_single_drone_times_and_path():
    # K = 1, R = 3, drone at (3.3, 0): retrieval point (1, 0) is 2.3 away: 11 full steps and one
    # of 0.1, holding after step 12; then 1.0 to (2, 0), R_com from the receiver: 5 steps.
    # T = 17, D_tot = 3.3.
    cfg = RelayConfig(n_agents=1)
    m = rollout(BaselinePolicy(cfg), cfg, _one_state([[3.3, 0.0]], 3.0))
    assert m["success"][0] and m["T_del"][0] == 17
    assert m["D_tot"][0] == pytest.approx(3.3)


def test_takeover_from_a_holder():
    # K = 2, R = 4: drone 0 already holds the message at (2, 0); drone 1 at (2, 3). The plan
    # (see test_baseline_planner) is drone 0 alone: 1.0 to (3, 0) takes 5 steps, drone 1 stays.
    cfg = RelayConfig(n_agents=2)
    eng = RelayEngine(cfg, 1)
    eng.reset(_one_state([[2.0, 0.0], [2.0, 3.0]], 4.0))
    eng.holds[0, 0] = True
    pol = BaselinePolicy(cfg)
    pol.reset_batch(eng, np.array([0]))
    while eng.active.any():
        a = pol.act_batch(eng)
        eng.step(a[..., :2] * cfg.sigma_p)
    m = eng.episode_metrics()
    assert m["success"][0] and m["T_del"][0] == 5
    assert m["D_tot"][0] == pytest.approx(1.0)
    assert np.allclose(eng.pos[0, 1], (2.0, 3.0))


@pytest.mark.parametrize("scenario", ["iso", "dir-jam"])
def test_takeover_after_random_play(scenario):
    # 20 random steps first, then a fresh BaselinePolicy takes over; it must still deliver
    cfg = RelayConfig.for_scenario(scenario, n_agents=5)
    n = 200
    eng = RelayEngine(cfg, n)
    eng.reset(sample_initial_states(cfg, n, np.random.default_rng(7)))
    rng = np.random.default_rng(8)
    for _ in range(20):
        a = rng.uniform(-1, 1, (n, 5, cfg.action_dim))
        eng.step(a[..., :2] * cfg.sigma_p, a[..., 2] * cfg.sigma_phi if cfg.directional else None)
    pol = BaselinePolicy(cfg)
    pol.reset_batch(eng, np.arange(n))
    while eng.active.any():
        a = pol.act_batch(eng)
        eng.step(a[..., :2] * cfg.sigma_p, a[..., 2] * cfg.sigma_phi if cfg.directional else None)
    assert (eng.w >= 1).all()


def _exact_obs(eng):
    """The global state of game 0 in float64 (same layout as relay_gym.core.observations)."""
    cfg = eng.config
    parts = [[eng.R[0]]]
    for k in range(cfg.n_agents):
        parts.append(eng.pos[0, k])
        if cfg.directional:
            parts.append([math.cos(eng.phi[0, k]), math.sin(eng.phi[0, k])])
        parts.append([float(eng.holds[0, k])])
    if cfg.jammer:
        parts += [eng.jam_pos[0], eng.jam_vel[0]]
    obs = np.concatenate([np.asarray(p, float) for p in parts])
    assert np.allclose(obs, global_state(eng)[0], atol=1e-5)  # the documented layout
    return obs


@pytest.mark.parametrize("scenario", ["iso", "dir-jam"])
def test_single_game_form_matches_the_batch(scenario):
    cfg = RelayConfig.for_scenario(scenario, n_agents=3)
    states = sample_initial_states(cfg, 4, np.random.default_rng(11))
    batch = rollout(BaselinePolicy(cfg), cfg, states)
    pol = BaselinePolicy(cfg)
    for i in range(4):
        eng = RelayEngine(cfg, 1)
        eng.reset(states.subset(i))
        pol.reset()
        while eng.active.any():
            a = pol.act(_exact_obs(eng))
            assert a.shape == (3, cfg.action_dim) and np.abs(a).max() <= 1.0
            dphi = a[None, :, 2] * cfg.sigma_phi if cfg.directional else None
            eng.step(a[None, :, :2] * cfg.sigma_p, dphi)
        m = eng.episode_metrics()
        assert m["T_del"][0] == batch["T_del"][i]
        assert m["V"][0] == pytest.approx(batch["V"][i], abs=1e-9)


def test_directional_carrier_turns_late_and_at_most_sigma_phi():
    # K = 1, directional, R = 3, drone at (1, 0) (retrieves at once) facing away (phi = pi):
    # it must carry 1.0 (5 steps) and turn pi = 8 sigma_phi. Deferred steering: it can only be
    # aligned after 8 turns, so it turns from the first step at sigma_phi each step and delivers
    # when it is within range and its gain is high enough.
    cfg = RelayConfig(n_agents=1, directional=True)
    eng = RelayEngine(cfg, 1)
    eng.reset(_one_state([[1.0, 0.0]], 3.0, phi=[math.pi]))
    pol = BaselinePolicy(cfg)
    pol.reset_batch(eng, np.array([0]))
    turns = []
    while eng.active.any():
        a = pol.act_batch(eng)
        turns.append(a[0, 0, 2] * cfg.sigma_phi)
        eng.step(a[..., :2] * cfg.sigma_p, a[..., 2] * cfg.sigma_phi)
    assert eng.w[0] >= 1
    assert max(abs(t) for t in turns) <= cfg.sigma_phi + 1e-12
    # g(theta) = 2 |cos(pi sin(theta) / 2)| >= d^2 is needed; at d = 1 this is |theta| <= 41.8
    # deg, so at least 7 of the 8 turns (pi - 7 pi / 8 = 22.5 deg) are made before delivery.
    assert sum(abs(t) for t in turns) >= 7 * cfg.sigma_phi - 1e-9


def test_directional_no_turn_when_aligned():
    # drone at (1, 0) facing the receiver (phi = 0): it never turns (pays no steering cost)
    cfg = RelayConfig(n_agents=1, directional=True)
    eng = RelayEngine(cfg, 1)
    eng.reset(_one_state([[1.0, 0.0]], 3.0, phi=[0.0]))
    pol = BaselinePolicy(cfg)
    pol.reset_batch(eng, np.array([0]))
    while eng.active.any():
        a = pol.act_batch(eng)
        assert a[0, 0, 2] == 0.0
        eng.step(a[..., :2] * cfg.sigma_p, a[..., 2] * cfg.sigma_phi)
    # step 1: it stays (in the sender's range) and receives; boresight range sqrt(2): the
    # receiver at 3 is 2 away, carrying 0.6 (steps 2-4) brings it to 1.4 <= 1.414: T = 4.
    assert eng.w[0] >= 1 and eng.t_del[0] == 4
    assert eng.path_length[0] == pytest.approx(0.6)


def test_single_game_form_delivers_from_float32_obs():
    # the env's observation is float32; the single-game form still delivers
    cfg = RelayConfig(n_agents=4, directional=True, jammer=True)
    states = sample_initial_states(cfg, 5, np.random.default_rng(12))
    pol = BaselinePolicy(cfg)
    for i in range(5):
        eng = RelayEngine(cfg, 1)
        eng.reset(states.subset(i))
        pol.reset()
        while eng.active.any():
            a = pol.act(global_state(eng)[0])
            eng.step(a[None, :, :2] * cfg.sigma_p, a[None, :, 2] * cfg.sigma_phi)
        assert eng.w[0] >= 1
