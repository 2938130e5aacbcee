"""Bad input gets a ValueError that names the field, and leaves the env usable and unchanged."""

import math

import gymnasium as gym
import numpy as np
import pytest

from relay_gym.core.config import RelayConfig
from relay_gym.envs.env import RelayEnv
from relay_gym.envs.vector_env import RelayVectorEnv


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"n_agents": 0}, "n_agents"),
        ({"n_agents": 2.5}, "n_agents"),
        ({"n_agents": True}, "n_agents"),
        ({"sigma_p": 0.0}, "sigma_p"),
        ({"sigma_p": -0.1}, "sigma_p"),
        ({"r_com": 0.0}, "r_com"),
        ({"r_com": math.inf}, "r_com"),
        ({"gamma": 0.0}, "gamma"),
        ({"gamma": 1.01}, "gamma"),
        ({"c_pos": -1.0}, "c_pos"),
        ({"sigma_phi": math.nan}, "sigma_phi"),
        ({"horizon_factor": 0.0}, "horizon_factor"),
        ({"n_elements": 0}, "n_elements"),
        ({"budget": "magic"}, "budget"),
        ({"n_agents": 21}, "budget"),  # the table stops at K = 20
        ({"directional": "yes"}, "directional"),
        ({"noise_pos": -0.1}, "noise_pos"),
    ],
)
def test_config_rejects_out_of_range(kwargs, field):
    with pytest.raises(ValueError, match=rf"RelayConfig\.{field}: got"):
        RelayConfig(**kwargs)


def test_unknown_action_type_and_render_mode():
    with pytest.raises(ValueError, match="action_type: got 'joystick'"):
        RelayEnv(action_type="joystick")
    with pytest.raises(ValueError, match="render_mode"):
        RelayEnv(render_mode="ascii")
    with pytest.raises(ValueError, match="n_agents"):
        gym.make("relay_gym/RelayIso-v0", n_agents=-1)
    with pytest.raises(ValueError, match=r"unknown keyword arguments \['speed'\]"):
        RelayEnv(speed=3.0)
    with pytest.raises(ValueError, match=r"unknown keyword arguments \['speed'\]"):
        RelayVectorEnv(num_envs=2, speed=3.0)


def _env(**kwargs):
    env = RelayEnv(n_agents=2, **kwargs)
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(
    "action, message",
    [
        (np.zeros((3, 2), dtype=np.float32), "shape"),
        (np.zeros((2, 3), dtype=np.float32), "shape"),
        (np.zeros(4, dtype=np.float32), "shape"),
        (np.array([[np.nan, 0.0], [0.0, 0.0]]), "NaN or infinite"),
        (np.array([[np.inf, 0.0], [0.0, 0.0]]), "NaN or infinite"),
        (np.array([["a", "b"], ["c", "d"]]), "dtype"),
    ],
)
def test_bad_continuous_actions(action, message):
    env = _env()
    before = env.engine.snapshot()
    with pytest.raises(ValueError, match=message):
        env.step(action)
    after = env.engine.snapshot()
    assert all(np.array_equal(before[k], after[k]) for k in before)
    env.step(np.zeros((2, 2), dtype=np.float32))  # still usable
    assert env.engine.t[0] == 1


@pytest.mark.parametrize(
    "action, message",
    [
        (np.array([0, 9]), r"allowed: 0\.\.8"),
        (np.array([-1, 0]), r"allowed: 0\.\.8"),
        (np.array([0, 1, 2]), "shape"),
        (np.array([0.5, 1.0]), "non-integer"),
        (np.array([True, False]), "dtype"),
    ],
)
def test_bad_discrete_actions(action, message):
    env = _env(action_type="discrete")
    with pytest.raises(ValueError, match=message):
        env.step(action)
    env.step(np.array([0, 1]))
    assert env.engine.t[0] == 1


def test_directional_discrete_allows_27():
    env = _env(action_type="discrete", directional=True)
    env.step(np.array([26, 0]))
    with pytest.raises(ValueError, match=r"0\.\.26"):
        env.step(np.array([27, 0]))


GOOD = {"R": 3.0, "agent_pos": [[0.5, 0.0], [1.5, 0.5]]}


@pytest.mark.parametrize(
    "state, message",
    [
        ({"agent_pos": GOOD["agent_pos"]}, "missing keys"),
        ({"R": 3.0, "agent_pos": [[0.5, 0.0]]}, r"agent_pos'\]: got shape \(1, 2\)"),
        ({**GOOD, "R": 0.0}, r"R'\]: got 0.0; must be > 0"),
        ({**GOOD, "R": -2.0}, "must be > 0"),
        ({**GOOD, "R": math.nan}, "non-finite"),
        ({"R": 3.0, "agent_pos": [[0.5, math.inf], [1.5, 0.5]]}, "non-finite"),
        ({**GOOD, "agent_phi": [0.0]}, r"agent_phi'\]: got shape"),
        ({**GOOD, "speed": 1.0}, "unknown keys"),
        ({**GOOD, "R": "far"}, "not numeric"),
        ([1, 2, 3], "expected a dict"),
    ],
)
def test_bad_explicit_states(state, message):
    env = _env()
    obs_before = env._obs().copy()
    with pytest.raises(ValueError, match=message):
        env.reset(options={"state": state})
    assert np.array_equal(env._obs(), obs_before)  # nothing changed
    env.reset(options={"state": GOOD})  # still usable
    assert env.engine.R[0] == 3.0


def test_jammer_and_directional_states_need_their_keys():
    env = RelayEnv(n_agents=2, jammer=True)
    with pytest.raises(ValueError, match="jammer_pos"):
        env.reset(options={"state": GOOD})
    env = RelayEnv(n_agents=2, directional=True)
    with pytest.raises(ValueError, match="agent_phi"):
        env.reset(options={"state": GOOD})


def test_unknown_reset_option():
    env = _env()
    with pytest.raises(ValueError, match="unknown keys"):
        env.reset(options={"stat": GOOD})


def test_vector_env_bad_actions_and_seeds():
    venv = RelayVectorEnv(num_envs=2, n_agents=2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((2, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="seeds"):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="autoreset_mode"):
        RelayVectorEnv(num_envs=2, autoreset_mode="never")
    with pytest.raises(ValueError, match="n_envs"):
        RelayVectorEnv(num_envs=0)
    obs, *_ = venv.step(np.zeros((2, 2, 2), dtype=np.float32))
    assert obs.shape == (2, 7)
