"""The Gymnasium env and vector env: API checks, seeding, batch-of-one equality, value identity."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import relay_gym
from relay_gym.envs.registration import ENV_IDS
from relay_gym.envs.vector_env import RelayVectorEnv
from tests.helpers import discounted_sum


@pytest.mark.parametrize("env_id", list(ENV_IDS))
@pytest.mark.parametrize("render_mode", [None, "rgb_array", "human"])
@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_check_env_every_id(env_id, render_mode, action_type):
    env = gym.make(env_id, n_agents=2, render_mode=render_mode, action_type=action_type)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the checker's notes on unbounded Box observations
        check_env(env.unwrapped, skip_render_check=render_mode is None)
    env.close()


def test_registration_is_idempotent():
    import importlib

    before = {k for k in gym.registry if k.startswith("relay_gym/")}
    importlib.reload(relay_gym)
    relay_gym.register_envs()
    after = {k for k in gym.registry if k.startswith("relay_gym/")}
    assert before == after == set(ENV_IDS)


def test_scenario_ids_fix_the_scenario():
    env = gym.make("relay_gym/RelayDirJam-v0", n_agents=4)
    cfg = env.unwrapped.config
    assert (cfg.directional, cfg.jammer, cfg.n_agents) == (True, True, 4)
    assert env.action_space.shape == (4, 3)
    assert env.observation_space.shape == (1 + 4 * 5 + 4,)
    # K = 4: 1.5 * ((1.1 * 8 + 2) / 0.2 + 4) = 1.5 * 58 = 87
    assert env.unwrapped.max_steps == 87
    env = gym.make("relay_gym/RelayIso-v0", n_agents=5, action_type="discrete")
    assert env.action_space == gym.spaces.MultiDiscrete([9] * 5)
    assert env.unwrapped.max_steps == 97  # K = 5, C_time = 1.5


def test_rgb_frame_is_an_image():
    env = gym.make("relay_gym/RelayDirJam-v0", n_agents=3, render_mode="rgb_array")
    env.reset(seed=3)
    for _ in range(5):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0  # not a blank picture


def test_global_state_layout():
    # K = 2 directional + jammer:
    # [R, x0, y0, cos0, sin0, b0, x1, y1, cos1, sin1, b1, jx, jy, jdx, jdy]
    env = gym.make("relay_gym/RelayDirJam-v0", n_agents=2)
    state = {"R": 3.0, "agent_pos": [[0.5, 0.0], [2.0, 1.0]], "agent_phi": [0.0, np.pi / 2],
             "jammer_pos": [1.0, -1.0], "jammer_vel": [0.1, 0.0]}  # fmt: skip
    obs, _ = env.reset(options={"state": state})
    expected = [3.0, 0.5, 0.0, 1.0, 0.0, 0.0, 2.0, 1.0, 0.0, 1.0, 0.0, 1.0, -1.0, 0.1, 0.0]
    assert obs == pytest.approx(np.array(expected, dtype=np.float32), abs=1e-6)
    names = relay_gym.core.observations.global_state_names(env.unwrapped.config)
    assert names[5] == "drone_0.has_message" and names[-1] == "jammer.dy" and len(names) == 15
    # isotropic, no jammer: no antenna and no jammer fields: [R, x0, y0, b0, x1, y1, b1]
    env = gym.make("relay_gym/RelayIso-v0", n_agents=2)
    obs, _ = env.reset(options={"state": {"R": 3.0, "agent_pos": [[0.5, 0.0], [2.0, 1.0]]}})
    assert obs.tolist() == [3.0, 0.5, 0.0, 0.0, 2.0, 1.0, 0.0]


def test_same_seed_same_episode():
    def episode(seed):
        env = gym.make("relay_gym/RelayDirJam-v0", n_agents=3)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        trace = [obs]
        for _ in range(30):
            obs, reward, *_ = env.step(env.action_space.sample())
            trace.append(obs)
        return np.stack(trace)

    assert np.array_equal(episode(11), episode(11))
    assert not np.array_equal(episode(11), episode(12))


def test_value_identity_on_random_episodes():
    # sum_t gamma^t r_t equals the episode's V (SPEC.md, "Reward and value").
    env = gym.make("relay_gym/RelayIsoJam-v0", n_agents=1, horizon_factor=1.0)
    env.action_space.seed(0)
    checked = 0
    for seed in range(6):
        env.reset(seed=seed)
        rewards, done, info = [], False, {}
        while not done:
            _, r, term, trunc, info = env.step(env.action_space.sample())
            rewards.append(r)
            done = term or trunc
        assert discounted_sum(rewards) == pytest.approx(info["episode_metrics"]["V"], abs=1e-9)
        checked += 1
    assert checked == 6


@pytest.mark.parametrize("scenario_id", ["relay_gym/RelayIso-v0", "relay_gym/RelayDirJam-v0"])
def test_vector_env_matches_single_envs(scenario_id):
    # Game i of the vector env reset with seed s plays the episodes of the single env with s + i.
    n = 3
    venv = gym.make_vec(scenario_id, num_envs=n, n_agents=2)
    assert isinstance(venv, RelayVectorEnv)
    envs = [gym.make(scenario_id, n_agents=2).unwrapped for _ in range(n)]
    vobs, _ = venv.reset(seed=5)
    obs = [e.reset(seed=5 + i)[0] for i, e in enumerate(envs)]
    assert np.array_equal(vobs, np.stack(obs))
    rng = np.random.default_rng(0)
    needs_reset, endings = [False] * n, 0
    for _ in range(150):
        actions = rng.uniform(-1, 1, size=venv.action_space.shape).astype(np.float32)
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions)
        for i, env in enumerate(envs):
            if needs_reset[i]:  # next-step autoreset: this step resets game i
                o, r, te, tr = env.reset()[0], 0.0, False, False
                needs_reset[i] = False
            else:
                o, r, te, tr, info = env.step(actions[i])
                if te or tr:
                    needs_reset[i] = True
                    endings += 1
                    assert vinfo["_episode_metrics"][i]
                    assert vinfo["episode_metrics"]["V"][i] == pytest.approx(
                        info["episode_metrics"]["V"]
                    )
            assert (
                np.array_equal(o, vobs[i]) and r == vrew[i] and te == vterm[i] and tr == vtrunc[i]
            )
    assert endings >= 3  # episodes of K = 2 last at most 71 steps


def test_vector_env_same_step_autoreset():
    venv = RelayVectorEnv(num_envs=2, n_agents=1, autoreset_mode="same_step")
    venv.reset(seed=0)
    zeros = np.zeros((2, 1, 2), dtype=np.float32)
    for _ in range(venv.max_steps):
        obs, rew, term, trunc, info = venv.step(zeros)
        if (term | trunc).any():
            break
    ended = term | trunc
    assert info["_final_obs"].tolist() == ended.tolist()
    assert info["final_info"]["_episode_metrics"].tolist() == ended.tolist()
    # the returned observation of an ended game is already the new episode's first one
    assert venv.engine.t[ended].tolist() == [0] * int(ended.sum())


def test_vector_env_partial_reset_and_explicit_states():
    venv = RelayVectorEnv(num_envs=3, n_agents=1)
    venv.reset(seed=1)
    state = {"R": 2.0, "agent_pos": [[1.0, 0.0]]}
    obs, _ = venv.reset(options={"state": state, "reset_mask": np.array([False, True, False])})
    assert obs[1].tolist() == [2.0, 1.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.array([1, 0, 1])})
