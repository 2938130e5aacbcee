"""The envs after the end of an episode, registered scenario IDs, the SB3 VecEnvs' seeds and
options, and clear errors (issue 9, items 6, 7, 10 and 11).

Expected behaviour from Gymnasium's and SB3's contracts: a step after the end keeps reporting the
end (warned once, like Gymnasium's own envs); a scenario ID fixes its scenario; a bad seed or
option is refused when it is given, naming it, and the object stays usable.
"""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

import relay_gym  # noqa: F401  (registers the IDs)
from relay_gym import RelayEnv
from relay_gym.core.config import RelayConfig
from relay_gym.envs.pettingzoo_env import parallel_env
from relay_gym.envs.sb3_vec_env import game_vec_env, slot_vec_env

# K = 1, R = 2, drone at (1, 0): the sender reaches it at step 1 (distance 1), it reaches the
# receiver at step 2 (distance 1): delivered, terminated at t = 2 (SPEC.md's one hop per step)
QUICK = {"R": 2.0, "agent_pos": [[1.0, 0.0]]}


# ------------------------------------------------------------------ 6. step after the end
def test_step_after_termination_keeps_reporting_it_and_warns_once():
    env = RelayEnv(n_agents=1)
    env.reset(options={"state": QUICK})
    still = np.zeros((1, 2), dtype=np.float32)
    env.step(still)
    obs, reward, terminated, truncated, _ = env.step(still)
    assert (terminated, truncated) == (True, False) and reward > 0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(3):
            after, reward, terminated, truncated, info = env.step(np.ones((1, 2)))
            assert (terminated, truncated, reward) == (True, False, 0.0)
            assert np.array_equal(after, obs)  # nothing moves after the end (absorbing)
            assert info["delivered"] is True
    assert sum("already" in str(w.message) for w in caught) == 1
    env.reset(options={"state": QUICK})  # a reset starts afresh (and may warn again later)
    assert env.step(still)[2] is False


def test_step_after_truncation_keeps_reporting_it():
    env = RelayEnv(n_agents=1, horizon_factor=0.1)  # T_max = ceil(0.1 * 38.5) = 4
    env.reset(options={"state": {"R": 5.0, "agent_pos": [[2.5, 3.0]]}})  # out of everyone's range
    ends = [env.step(np.zeros((1, 2)))[2:4] for _ in range(4)]
    assert ends == [(False, False)] * 3 + [(False, True)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, reward, terminated, truncated, _ = env.step(np.zeros((1, 2)))
    assert (terminated, truncated, reward) == (False, True, 0.0)
    assert env.engine.t[0] == 4


# ------------------------------------------------------------------ 7. scenario IDs
@pytest.mark.parametrize(
    "env_id, override",
    [
        ("relay_gym/RelayIso-v0", {"directional": True}),
        ("relay_gym/RelayIso-v0", {"jammer": True}),
        ("relay_gym/RelayDirJam-v0", {"jammer": False}),
        ("relay_gym/RelayDir-v0", {"config": RelayConfig(n_agents=2)}),
    ],
)
def test_a_scenario_id_refuses_a_conflicting_override(env_id, override):
    name = next(iter(override))
    with pytest.raises(ValueError, match=name if name != "config" else "directional"):
        gym.make(env_id, **override)
    with pytest.raises(ValueError, match=name if name != "config" else "directional"):
        gym.make_vec(env_id, num_envs=2, **override)


def test_a_scenario_id_takes_agreeing_and_other_parameters():
    env = gym.make("relay_gym/RelayDirJam-v0", n_agents=2, directional=True, sigma_p=0.1)
    assert env.unwrapped.config.scenario == "dir-jam" and env.unwrapped.config.sigma_p == 0.1
    venv = gym.make_vec("relay_gym/RelayIsoJam-v0", num_envs=2, n_agents=2)
    assert venv.config.scenario == "iso-jam"
    free = gym.make("relay_gym/Relay-v0", directional=True)  # the free ID takes any scenario
    assert free.unwrapped.config.scenario == "dir"


# ------------------------------------------------------------------ 10. SB3 VecEnvs
@pytest.mark.parametrize("make", [slot_vec_env, game_vec_env])
@pytest.mark.parametrize("seed", [-1, 2.5, "3", True])
def test_a_bad_seed_is_refused_when_given(make, seed):
    venv = make(2, n_agents=2)
    venv.seed(5)
    with pytest.raises(ValueError, match="seed"):
        venv.seed(seed)
    first = venv.reset()  # still usable, with the seed given before
    again = make(2, n_agents=2)
    again.seed(5)
    assert np.array_equal(first, again.reset())


@pytest.mark.parametrize("make", [slot_vec_env, game_vec_env])
def test_bad_options_are_refused_when_given_and_reset_still_works(make):
    venv = make(2, n_agents=2)
    n = venv.num_envs
    with pytest.raises(ValueError, match="R"):
        venv.set_options({"state": {"R": -1.0, "agent_pos": [[1.0, 0.0], [2.0, 0.0]]}})
    venv.reset()
    with pytest.raises(ValueError, match=str(n)):
        venv.set_options([{}] * (n + 1))
    with pytest.raises(ValueError, match="options"):
        venv.set_options(["state"] * n)
    venv.reset()
    good = {"state": {"R": 3.0, "agent_pos": [[1.0, 0.0], [2.0, 0.0]]}}
    venv.set_options(good)
    venv.reset()
    assert venv.engine.R.tolist() == [3.0, 3.0]


# ------------------------------------------------------------------ 11. clear errors
def test_a_bad_pettingzoo_action_names_the_agent():
    env = parallel_env(n_agents=3)
    env.reset(seed=0)
    actions = {a: np.zeros(2, dtype=np.float32) for a in env.agents}
    actions["drone_1"] = np.zeros(3, dtype=np.float32)
    with pytest.raises(ValueError, match="drone_1"):
        env.step(actions)
    actions["drone_1"] = np.zeros(2, dtype=np.float32)
    env.step(actions)  # still usable


def test_numpy_integers_are_integers():
    cfg = RelayConfig(n_agents=np.int64(3), n_elements=np.int32(2))
    assert cfg.n_agents == 3 and type(cfg.n_agents) is int and type(cfg.n_elements) is int
    assert RelayEnv(n_agents=np.int64(2)).config.n_agents == 2


def test_a_derived_budget_for_a_huge_k_is_a_clear_limit():
    with pytest.raises(ValueError, match="n_agents"):
        RelayConfig(n_agents=10000, budget="derived")


@pytest.mark.parametrize("make", [slot_vec_env, game_vec_env])
def test_sb3_vec_env_game_g_with_noise_is_relay_env_seeded_seed_plus_g(make):
    # the seeding rule of every batched view (relay_gym.envs.seeding), noise included: game g
    # draws its initial states and its transition noise from its own generator, seeded 7 + g
    n, K = 3, 2
    venv = make(n, n_agents=K, noise_pos=0.05, seed=7)
    venv.reset()
    envs = [RelayEnv(n_agents=K, noise_pos=0.05) for _ in range(n)]
    for g, env in enumerate(envs):
        env.reset(seed=7 + g)
    rng = np.random.default_rng(0)
    live = np.ones(n, dtype=bool)
    for _ in range(30):
        joint = rng.uniform(-1, 1, size=(n, K, 2))
        venv.step(joint.reshape(venv.num_envs, -1) if make is slot_vec_env else joint)
        for g, env in enumerate(envs):
            if live[g]:
                _, _, term, trunc, _ = env.step(joint[g])
                if term or trunc:
                    live[g] = False  # the VecEnv has already started game g's next episode
                else:
                    np.testing.assert_array_equal(venv.engine.pos[g], env.engine.pos[0])
