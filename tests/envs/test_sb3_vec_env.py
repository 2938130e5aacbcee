"""The SB3 views: slot layout, the end-of-episode contract, seeding, SB3 learning smoke tests,
equality of trajectories with the engine and the PettingZoo view, and SB3's check_env."""

from __future__ import annotations

import subprocess
import sys

import gymnasium
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from stable_baselines3 import PPO, SAC  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.monitor import Monitor  # noqa: E402
from stable_baselines3.common.vec_env import VecEnv  # noqa: E402

from relay_gym.core.actions import ActionDecoder  # noqa: E402
from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.core.engine import RelayEngine  # noqa: E402
from relay_gym.core.initial_states import sample_initial_states  # noqa: E402
from relay_gym.core.observations import global_state, local_observations  # noqa: E402
from relay_gym.envs.sb3_vec_env import game_vec_env, slot_vec_env  # noqa: E402


def small_net() -> dict:
    """Fresh policy kwargs (SB3 writes into the dict it is given)."""
    return {"net_arch": [16, 16]}


# budget(1.5; 2) from SPEC.md's table: 0.008563631604393761 * 2.25 + 0.2630189822526008 * 1.5
# + 0.5842598858548388 = 0.9980565303
BUDGET_1_5_K2 = 0.008563631604393761 * 2.25 + 0.2630189822526008 * 1.5 + 0.5842598858548388
# Game 0 delivers at step 2: R = 1.5, both drones within 1 of the sender at step 1 (0.75 and
# sqrt(0.75^2 + 0.5^2) = 0.90), drone 0 then 0.75 from the receiver. Game 1 never does: its
# drones are 3.9 from the sender and 6 apart.
DELIVERS = {"R": 1.5, "agent_pos": [[0.75, 0.0], [0.75, 0.5]]}
NEVER = {"R": 5.0, "agent_pos": [[2.5, 3.0], [2.5, -3.0]]}


def test_slot_layout_and_team_reward() -> None:
    venv = slot_vec_env(3, n_agents=2, seed=0)
    assert isinstance(venv, VecEnv) and venv.num_envs == 6
    venv.set_options([{"state": NEVER}, {}, {"state": DELIVERS}, {}, {}, {}])
    obs = venv.reset()
    # slot 2 * 1 + 1 = 3 is drone 1 of game 1 (DELIVERS): at (0.75, 0.5), s (-0.75, -0.5),
    # r (0.75, -0.5), b 0, drone 0 at (0, -0.5), b 0
    np.testing.assert_allclose(obs[3], [-0.75, -0.5, 0.75, -0.5, 0, 0, -0.5, 0], atol=1e-6)
    # slot 0 is drone 0 of game 0 (NEVER) at (2.5, 3): s (-2.5, -3), r (2.5, -3), drone 1 (0, -6)
    np.testing.assert_allclose(obs[0], [-2.5, -3, 2.5, -3, 0, 0, -6, 0], atol=1e-6)
    np.testing.assert_array_equal(obs.reshape(3, 2, -1), local_observations(venv.engine))
    before = venv.engine.pos.copy()
    actions = np.zeros((6, 2), dtype=np.float32)
    actions[5] = [1.0, 0.0]  # slot 5: drone 1 of game 2 moves sigma_p = 0.2 along x
    _, rewards, dones, _ = venv.step(actions)
    moved = venv.engine.pos - before
    expected = np.zeros_like(moved)
    expected[2, 1, 0] = 0.2
    np.testing.assert_allclose(moved, expected, atol=1e-12)
    # team reward: game 2 pays c_pos |dp|^2 = 0.5 * 0.04 = 0.02 in both its slots
    np.testing.assert_allclose(rewards, [0, 0, 0, 0, -0.02, -0.02], atol=1e-7)
    assert rewards.dtype == np.float32 and not dones.any()


def test_with_global_state_split() -> None:
    venv = slot_vec_env(2, n_agents=3, directional=True, with_global_state=True, seed=1)
    obs = venv.reset()
    # local dir, K = 3: 4 + 2 + 1 + 2 * 5 = 17; global 1 + 3 * 5 = 16
    assert venv.agent_obs_size == 17 and venv.global_state_size == 16
    assert obs.shape == (6, 33) and len(venv.observation_names(2)) == 33
    np.testing.assert_array_equal(obs[:, :17].reshape(2, 3, 17), local_observations(venv.engine))
    np.testing.assert_array_equal(obs[4, 17:], global_state(venv.engine)[1])
    assert venv.observation_names(0)[17] == "global.R"


def test_end_of_episode_contract() -> None:
    # horizon_factor 1.0, K = 2: T_max = ceil((1.1 * 6 + 2) / 0.2 + 2) = 45
    venv = slot_vec_env(2, n_agents=2, horizon_factor=1.0, seed=2)
    venv.set_options([{"state": DELIVERS}, {}, {"state": NEVER}, {}])
    venv.reset()
    stay = np.zeros((4, 2), dtype=np.float32)
    _, _, dones, infos = venv.step(stay)
    assert not dones.any() and infos == [{}, {}, {}, {}]
    obs, rewards, dones, infos = venv.step(stay)
    # step 2: game 0 delivers; reward 0.99 * budget(1.5; 2) in both its slots
    np.testing.assert_array_equal(dones, [True, True, False, False])
    np.testing.assert_allclose(rewards[:2], 0.99 * BUDGET_1_5_K2, rtol=1e-6)
    # terminal observations, both drones holding the message: drone 0 at (0.75, 0):
    # s (-0.75, 0), r (0.75, 0), b 1, drone 1 (0, 0.5) b 1; drone 1 the mirror
    np.testing.assert_allclose(
        infos[0]["terminal_observation"], [-0.75, 0, 0.75, 0, 1, 0, 0.5, 1], atol=1e-6
    )
    np.testing.assert_allclose(
        infos[1]["terminal_observation"], [-0.75, -0.5, 0.75, -0.5, 1, 0, -0.5, 1], atol=1e-6
    )
    assert infos[0]["TimeLimit.truncated"] is False and infos[1]["TimeLimit.truncated"] is False
    # one episode record per game, in its first slot: r = the team return, l = 2
    assert infos[0]["episode"]["r"] == pytest.approx(0.99 * BUDGET_1_5_K2, abs=1e-9)
    assert infos[0]["episode"]["l"] == 2 and "episode" not in infos[1]
    assert infos[1]["episode_metrics"]["T_del"] == 2 and infos[1]["episode_metrics"]["success"]
    # V = gamma^2 budget
    assert infos[0]["episode_metrics"]["V"] == pytest.approx(0.99**2 * BUDGET_1_5_K2)
    # the game restarted: the returned observations are the new episode's, flags cleared
    np.testing.assert_array_equal(obs[:2], local_observations(venv.engine)[0])
    assert venv.engine.t[0] == 0 and obs[0][4] == 0.0 and obs[1][4] == 0.0
    for t in range(3, 46):
        _, _, dones, infos = venv.step(stay)
        records = [i for i, info in enumerate(infos) if "episode" in info]
        assert all(i % 2 == 0 for i in records)  # never in slot g * K + 1
        assert dones[2] == dones[3] == (t == 45)
    # game 1 is truncated at T_max = 45 without delivery: bootstrapped by SB3
    assert infos[2]["TimeLimit.truncated"] is True and infos[3]["TimeLimit.truncated"] is True
    assert infos[2]["episode"] == {"r": 0.0, "l": 45, "t": infos[2]["episode"]["t"]}
    assert "episode" not in infos[3] and infos[3]["episode_metrics"]["success"] is False
    np.testing.assert_allclose(
        infos[3]["terminal_observation"], [-2.5, 3, 2.5, 3, 0, 0, 6, 0], atol=1e-6
    )


class RecordEpisodes(BaseCallback):
    """Team returns and lengths of every finished game, from the reward stream of slot g * K."""

    def __init__(self, n_agents: int) -> None:
        super().__init__()
        self.K = n_agents
        self.episodes: list[tuple[float, int]] = []
        self.running: np.ndarray | None = None

    def _on_step(self) -> bool:
        rewards, dones = self.locals["rewards"], self.locals["dones"]
        first = rewards[:: self.K].astype(np.float64)  # slot g * K of each game
        if self.running is None:
            self.running = np.zeros((first.shape[0], 2))
        self.running += np.stack([first, np.ones_like(first)], axis=1)
        for g in np.flatnonzero(dones[:: self.K]):
            self.episodes.append((self.running[g, 0], int(self.running[g, 1])))
            self.running[g] = 0.0
        return True


def test_sb3_logs_one_episode_per_game() -> None:
    # horizon_factor 0.2, K = 2: T_max = ceil(0.2 * 45) = 9, so many games end in 64 steps
    venv = slot_vec_env(3, n_agents=2, horizon_factor=0.2, seed=3)
    callback = RecordEpisodes(n_agents=2)
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0,
                policy_kwargs=small_net(), device="cpu")  # fmt: skip
    model.learn(total_timesteps=6 * 64, callback=callback)
    logged = [(ep["r"], ep["l"]) for ep in model.ep_info_buffer]
    assert 3 * (64 // 9) <= len(callback.episodes) < 100  # one record per game, not K
    assert len(logged) == len(callback.episodes)
    np.testing.assert_allclose(logged, callback.episodes, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize(
    ("algo", "action_type"), [(PPO, "discrete"), (PPO, "continuous"), (SAC, "continuous")]
)
def test_sb3_learns_without_error(algo: type, action_type: str) -> None:
    venv = slot_vec_env(2, n_agents=3, directional=True, jammer=True, horizon_factor=1.0,
                        action_type=action_type, seed=4)  # fmt: skip
    if algo is PPO:
        model = PPO("MlpPolicy", venv, n_steps=64, batch_size=128, n_epochs=2, seed=0,
                    policy_kwargs=small_net(), device="cpu")  # fmt: skip
    else:
        model = SAC("MlpPolicy", venv, learning_starts=120, batch_size=64, buffer_size=5000,
                    train_freq=4, gradient_steps=1, seed=0, policy_kwargs=small_net(),
                    device="cpu")  # fmt: skip
    model.learn(total_timesteps=2400)
    assert model.num_timesteps >= 2400
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape[0] == 6


def test_game_vec_env_centralized_batch() -> None:
    venv = game_vec_env(2, n_agents=2, horizon_factor=1.0, seed=5)
    assert venv.num_envs == 2 and venv.action_space.shape == (2, 2)
    venv.set_options([{"state": DELIVERS}, {"state": NEVER}])
    obs = venv.reset()
    # global state of DELIVERS: R, then x, y, b per drone
    np.testing.assert_allclose(obs[0], [1.5, 0.75, 0, 0, 0.75, 0.5, 0], atol=1e-6)
    stay = np.zeros((2, 2, 2), dtype=np.float32)
    venv.step(stay)
    _, rewards, dones, infos = venv.step(stay)
    np.testing.assert_array_equal(dones, [True, False])
    assert infos[0]["episode"]["l"] == 2 and infos[0]["TimeLimit.truncated"] is False
    np.testing.assert_allclose(infos[0]["terminal_observation"], [1.5, 0.75, 0, 1, 0.75, 0.5, 1])
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=32, n_epochs=1, seed=0,
                policy_kwargs=small_net(), device="cpu")  # fmt: skip
    model.learn(total_timesteps=128)


def test_seed_reset_infos_and_attributes() -> None:
    a, b = slot_vec_env(2, n_agents=3), slot_vec_env(2, n_agents=3)
    assert a.seed(11) == [11] * 6
    b.seed(11)
    np.testing.assert_array_equal(a.reset(), b.reset())
    a.seed(12)
    b.seed(13)
    assert not np.array_equal(a.reset(), b.reset())
    assert a.reset_infos == [{}] * 6
    assert a.get_attr("n_agents") == [3] * 6
    assert a.get_attr("agent_index") == [0, 1, 2, 0, 1, 2]
    assert a.get_attr("game_index", indices=[4, 5]) == [1, 1]
    a.set_attr("note", "x")
    assert a.get_attr("note", indices=0) == ["x"]
    assert a.env_method("observation_names", 1, indices=[0, 1]) == [a.observation_names(1)] * 2
    assert a.env_is_wrapped(Monitor) == [False] * 6
    with pytest.raises(ValueError, match="actions: got shape"):
        a.step(np.zeros((5, 2)))
    with pytest.raises(ValueError, match="n_games: got 0"):
        slot_vec_env(0, n_agents=3)


@pytest.mark.parametrize("action_type", ["discrete", "continuous"])
def test_same_trajectory_in_engine_pettingzoo_and_slot_env(action_type: str) -> None:
    pytest.importorskip("pettingzoo")
    from relay_gym.envs.pettingzoo_env import parallel_env

    config = RelayConfig(n_agents=3, directional=True, jammer=True, horizon_factor=1.0)
    seed = 7
    engine = RelayEngine(config, 1)
    engine.reset(sample_initial_states(config, 1, np.random.default_rng(seed)))
    decoder = ActionDecoder(config, action_type)
    pz = parallel_env(config=config, action_type=action_type)
    pz_obs, _ = pz.reset(seed=seed)
    venv = slot_vec_env(1, config=config, action_type=action_type, seed=seed)
    slot_obs = venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(config.max_steps):
        ref = local_observations(engine)[0]  # (K, D)
        np.testing.assert_array_equal(np.stack([pz_obs[a] for a in pz.possible_agents]), ref)
        np.testing.assert_array_equal(slot_obs, ref)
        if action_type == "discrete":
            act = rng.integers(0, 27, size=3)
        else:
            act = rng.uniform(-1, 1, size=(3, 3)).astype(np.float32)
        dp, dphi = decoder.decode(act[None], 1)
        result = engine.step(dp, dphi)
        pz_obs, pz_rew, pz_term, pz_trunc, _ = pz.step({f"drone_{k}": act[k] for k in range(3)})
        slot_obs, slot_rew, slot_done, slot_infos = venv.step(act)
        assert pz_rew["drone_2"] == result.reward[0]
        np.testing.assert_array_equal(slot_rew, np.float32(result.reward[0]))
        assert pz_term["drone_0"] == result.terminated[0]
        assert pz_trunc["drone_0"] == result.truncated[0]
        if result.terminated[0] or result.truncated[0]:
            final = local_observations(engine)[0]
            assert slot_done.all()
            for k in range(3):
                np.testing.assert_array_equal(pz_obs[f"drone_{k}"], final[k])
                np.testing.assert_array_equal(slot_infos[k]["terminal_observation"], final[k])
            break
    else:
        pytest.fail("the episode did not end by T_max")


@pytest.mark.parametrize(
    "env_id",
    ["relay_gym/Relay-v0", "relay_gym/RelayIsoJam-v0", "relay_gym/RelayDir-v0",
     "relay_gym/RelayDirJam-v0"],
)  # fmt: skip
def test_sb3_check_env_on_the_centralized_env(env_id: str) -> None:
    pytest.importorskip("relay_gym.envs.env")
    env = gymnasium.make(env_id)
    check_env(env.unwrapped, warn=True)
    check_env(env, warn=True)


def test_core_package_imports_without_sb3_or_pettingzoo() -> None:
    code = (
        "import sys, relay_gym, relay_gym.core.observations, relay_gym.envs.view_config\n"
        "heavy = {'stable_baselines3', 'torch', 'pettingzoo'} & set(sys.modules)\n"
        "assert not heavy, heavy\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
