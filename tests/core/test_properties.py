"""Property-based tests (hypothesis) of SPEC.md's invariants over random configs, states, actions.

* holders never shrink (b_k = 1 stays 1);
* a drone moves at most sigma_p per step, whatever the action (huge ones included), without noise;
* the discounted return sum_t gamma^t r_t equals the episode's V;
* the end is absorbing: once a game is delivered (w = 2) or truncated nothing changes any more;
* game i of RelayVectorEnv seeded s plays RelayEnv seeded s + i, noise included;
* the same seed and actions give the same episode.

Arrays come from numpy generators seeded by hypothesis, so each example is cheap and reproducible.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from relay_gym import RelayEnv
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.envs.vector_env import RelayVectorEnv

FAST = settings(max_examples=25, deadline=None, derandomize=True)

configs = st.builds(
    RelayConfig,
    n_agents=st.integers(1, 4),
    directional=st.booleans(),
    jammer=st.booleans(),
    horizon_factor=st.sampled_from([0.2, 0.35, 0.5]),
)
seeds = st.integers(0, 2**31 - 1)
#: How far actions reach beyond [-1, 1]: in range, clipped, and far beyond (overflow of |a|^2).
scales = st.sampled_from([1.0, 3.0, 1e200])


def _actions(rng: np.random.Generator, n: int, config: RelayConfig, scale: float) -> np.ndarray:
    """(n, K, d) raw actions: mostly towards the receiver (so some games deliver), times scale."""
    a = rng.uniform(-1.0, 1.0, size=(n, config.n_agents, config.action_dim))
    a[..., 0] = rng.uniform(-0.3, 1.0, size=(n, config.n_agents))
    return a * scale


def _engine(config: RelayConfig, n: int, seed: int) -> tuple[RelayEngine, np.random.Generator]:
    rng = np.random.default_rng(seed)
    engine = RelayEngine(config, n)
    engine.reset(sample_initial_states(config, n, rng))
    return engine, rng


def _step(engine: RelayEngine, actions: np.ndarray):
    dp = engine.config.sigma_p * actions[..., :2]
    dphi = engine.config.sigma_phi * actions[..., 2] if engine.config.directional else None
    return engine.step(dp, dphi)


@FAST
@given(config=configs, seed=seeds, scale=scales)
def test_holders_never_shrink_and_moves_are_at_most_sigma_p(config, seed, scale):
    engine, rng = _engine(config, 6, seed)
    while engine.active.any():
        holds, pos, active = engine.holds.copy(), engine.pos.copy(), engine.active.copy()
        actions = _actions(rng, 6, config, scale)
        _step(engine, actions)
        assert np.all(engine.holds >= holds)
        moved = np.hypot(*(engine.pos - pos).transpose(2, 0, 1))  # (n, K)
        assert np.all(moved <= config.sigma_p * (1 + 1e-12))
        # a request beyond the ball is scaled onto it: an active drone then moves sigma_p
        beyond = (np.abs(actions[..., :2]).max(axis=-1) > 1.0) & active[:, None]
        beyond &= np.hypot(actions[..., 0], actions[..., 1]) > 1.0
        np.testing.assert_allclose(moved[beyond], config.sigma_p, rtol=1e-9)


@FAST
@given(config=configs, seed=seeds, scale=scales)
def test_discounted_return_equals_v(config, seed, scale):
    engine, rng = _engine(config, 6, seed)
    ret, discount = np.zeros(6), np.ones(6)
    while engine.active.any():
        active = engine.active.copy()
        result = _step(engine, _actions(rng, 6, config, scale))
        ret += np.where(active, discount * result.reward, 0.0)
        discount = np.where(active, discount * config.gamma, discount)
    v = engine.episode_metrics()["V"]
    np.testing.assert_allclose(ret, v, rtol=1e-10, atol=1e-10)


@FAST
@given(config=configs, seed=seeds, scale=scales, extra=st.integers(1, 5))
def test_the_end_is_absorbing(config, seed, scale, extra):
    engine, rng = _engine(config, 5, seed)
    while engine.active.any():
        _step(engine, _actions(rng, 5, config, scale))
    _step(engine, _actions(rng, 5, config, scale))  # w: 1 -> 2 for games delivered last step
    frozen = engine.snapshot()
    metrics = engine.episode_metrics()
    for _ in range(extra):
        result = _step(engine, _actions(rng, 5, config, scale))
        assert np.all(result.reward == 0.0)
        assert not result.terminated.any() and not result.truncated.any()
    now = engine.snapshot()
    for key in frozen:
        assert np.array_equal(frozen[key], now[key]), key
    for key, value in engine.episode_metrics().items():
        assert np.array_equal(value, metrics[key]), key


@settings(max_examples=15, deadline=None, derandomize=True)
@given(config=configs, seed=seeds, n=st.integers(1, 4), data=st.data(),
       noise=st.sampled_from([0.0, 0.05]))  # fmt: skip
def test_single_env_equals_game_i_of_the_vector_env(config, seed, n, data, noise):
    i = data.draw(st.integers(0, n - 1))
    game = {"n_agents": config.n_agents, "directional": config.directional,
            "jammer": config.jammer, "horizon_factor": config.horizon_factor,
            "noise_pos": noise, "noise_phi": noise}  # fmt: skip
    venv = RelayVectorEnv(num_envs=n, **game)
    env = RelayEnv(**game)
    vobs, _ = venv.reset(seed=seed)
    obs, _ = env.reset(seed=seed + i)
    assert np.array_equal(vobs[i], obs)
    rng = np.random.default_rng(seed)
    pending = False  # next-step autoreset: the step after an end resets the game
    for _ in range(3 * config.max_steps):
        actions = _actions(rng, n, config, 1.0)
        vobs, vrew, vterm, vtrunc, _ = venv.step(actions)
        if pending:
            obs, rew, term, trunc = env.reset()[0], 0.0, False, False
        else:
            obs, rew, term, trunc, _ = env.step(actions[i])
        pending = term or trunc
        assert np.array_equal(vobs[i], obs)
        assert (vrew[i], vterm[i], vtrunc[i]) == (rew, term, trunc)


@FAST
@given(config=configs, seed=seeds, noise=st.sampled_from([0.0, 0.05]))
def test_the_same_seed_gives_the_same_episode(config, seed, noise):
    def episode() -> list:
        env = RelayEnv(config=RelayConfig(**{**config.__dict__, "noise_pos": noise}))
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed + 1)
        out, done = [obs], False
        while not done:
            obs, reward, term, trunc, _ = env.step(_actions(rng, 1, config, 1.0)[0])
            out += [obs, reward]
            done = term or trunc
        return out

    first, second = episode(), episode()
    assert len(first) == len(second)
    assert all(np.array_equal(a, b) for a, b in zip(first, second, strict=True))
