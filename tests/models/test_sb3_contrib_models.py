"""sb3-contrib models in the harness: TQC through relay-eval, RecurrentPPO with its LSTM state
carried through each episode (compared with SB3's own recurrent predict loop)."""

import csv

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

from sb3_contrib import TQC, RecurrentPPO  # noqa: E402

from relay_gym.core.actions import ActionDecoder  # noqa: E402
from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.core.engine import RelayEngine  # noqa: E402
from relay_gym.core.observations import drone_observations  # noqa: E402
from relay_gym.envs.sb3_vec_env import game_vec_env, slot_vec_env  # noqa: E402
from relay_gym.evaluation.cli import main as eval_main  # noqa: E402
from relay_gym.evaluation.entry_points import resolve_policy  # noqa: E402
from relay_gym.evaluation.states import evaluation_states  # noqa: E402
from relay_gym.models.sb3 import RecurrentSB3Policy, save_sb3_model  # noqa: E402


def test_tqc_model_plays_through_relay_eval(tmp_path):
    env = game_vec_env(2, n_agents=2, horizon_factor=1.0, action_type="continuous", seed=0)
    model = TQC("MlpPolicy", env, learning_starts=20, buffer_size=500, batch_size=16,
                policy_kwargs={"net_arch": [16]}, device="cpu", seed=0)  # fmt: skip
    model.learn(60)
    path = save_sb3_model(model, tmp_path / "tqc.zip", env)
    out = tmp_path / "ev"
    assert eval_main(["--policy", str(path), "--agents", "2", "--scenario", "iso",
                      "--n-states", "4", "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    with open(out / "results.csv") as f:
        assert sum(r["policy"] == str(path) for r in csv.DictReader(f)) == 4


def test_recurrent_ppo_carries_its_lstm_state(tmp_path):
    K = 2
    env = slot_vec_env(2, n_agents=K, horizon_factor=1.0, action_type="discrete", seed=0)
    model = RecurrentPPO("MlpLstmPolicy", env, n_steps=8, batch_size=16, n_epochs=1,
                         policy_kwargs={"lstm_hidden_size": 8, "net_arch": [8]}, device="cpu",
                         seed=0)  # fmt: skip
    model.learn(32)
    path = save_sb3_model(model, tmp_path / "rppo.zip", env)
    config = RelayConfig(n_agents=K)
    policy = resolve_policy(str(path), config)
    assert isinstance(policy, RecurrentSB3Policy)
    _, states = evaluation_states(config, 3)
    # the harness's steps against SB3's own loop: predict(obs, state, episode_start) per step
    engine = RelayEngine(config, 3)
    engine.reset(states)
    mirror = RelayEngine(config, 3)
    mirror.reset(states)
    policy.reset_batch(engine, np.arange(3))
    state, start = None, np.ones(3 * K, dtype=bool)
    dec = ActionDecoder(config, "discrete")
    for _ in range(6):
        a_harness = policy.act_batch(engine)
        obs = drone_observations(mirror, "local", False).reshape(3 * K, -1)
        a_sb3, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
        start[:] = False
        np.testing.assert_array_equal(a_harness, a_sb3.reshape(3, K))
        engine.step(*dec.decode(a_harness, 3))
        mirror.step(*dec.decode(a_sb3.reshape(3, K), 3))
    # a reset restarts the state: the first action equals that of a fresh policy
    fresh = resolve_policy(str(path), config)
    engine.reset(states)
    policy.reset_batch(engine, np.arange(3))
    fresh.reset_batch(engine, np.arange(3))
    np.testing.assert_array_equal(policy.act_batch(engine), fresh.act_batch(engine))
