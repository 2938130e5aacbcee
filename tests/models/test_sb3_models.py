"""SB3 models in the harness: save with metadata, load as a BatchPolicy, play with rollout.

The reference for what a loaded model must do is the SB3 VecEnv it was trained on: started from
the same states and stepped with ``model.predict`` on the VecEnv's own observations, each game's
first episode must give exactly the metrics that ``rollout`` gives with the loaded policy.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.core.observation_spec import ObservationSpec  # noqa: E402
from relay_gym.core.policy import BatchPolicy  # noqa: E402
from relay_gym.core.rollout import rollout  # noqa: E402
from relay_gym.envs.sb3_vec_env import game_vec_env, slot_vec_env  # noqa: E402
from relay_gym.evaluation.states import sample_states  # noqa: E402
from relay_gym.models.sb3 import (  # noqa: E402
    load_sb3_policy,
    meta_path,
    save_sb3_model,
)


def _train(venv, steps: int = 256) -> PPO:
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=32, n_epochs=1, seed=0,
                policy_kwargs={"net_arch": [16]}, device="cpu")  # fmt: skip
    model.learn(total_timesteps=steps)
    return model


def _first_episodes(venv, model, states, spg: int) -> dict[str, np.ndarray]:
    """Each game's first-episode metrics, stepping ``venv`` with ``model.predict``."""
    n = len(states)
    assert venv.num_envs == n * spg
    venv.set_options([{"state": states.as_dict(s // spg)} for s in range(n * spg)])
    obs = venv.reset()
    got: dict[int, dict] = {}
    while len(got) < n:
        actions, _ = model.predict(obs, deterministic=True)
        obs, _, dones, infos = venv.step(actions)
        for g in range(n):
            if dones[g * spg] and g not in got:
                got[g] = infos[g * spg]["episode_metrics"]
    return {k: np.array([got[g][k] for g in range(n)]) for k in ("success", "T_del", "V", "D_tot")}


def _same_metrics(a: dict, b: dict) -> None:
    np.testing.assert_array_equal(a["success"], b["success"])
    np.testing.assert_array_equal(a["T_del"], b["T_del"])
    np.testing.assert_allclose(a["V"], b["V"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(a["D_tot"], b["D_tot"], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    ("observation", "with_global_state", "action_type"),
    [("local", False, "discrete"), ("maddpg", True, "continuous")],
)
def test_slot_model_round_trip(tmp_path, observation, with_global_state, action_type) -> None:
    cfg = RelayConfig(n_agents=2, jammer=True, horizon_factor=1.0)
    venv = slot_vec_env(4, config=cfg, action_type=action_type, observation=observation,
                        with_global_state=with_global_state, seed=0)  # fmt: skip
    model = _train(venv)
    path = save_sb3_model(model, tmp_path / "m", venv, extra={"steps": 256})
    assert path == tmp_path / "m.zip" and path.exists()
    meta = json.loads(meta_path(path).read_text())
    assert meta_path(path) == tmp_path / "m.meta.json"
    assert (meta["algorithm"], meta["view"], meta["n_agents"]) == ("PPO", "slot", 2)
    # read from the env: the scenario named by its (directional, jammer), the training horizon
    assert (meta["scenario"], meta["horizon_factor"]) == ("iso-jam", 1.0)
    assert (meta["observation"], meta["with_global_state"]) == (observation, with_global_state)
    assert meta["action_type"] == action_type
    assert meta["extra"] == {"steps": 256}

    policy = load_sb3_policy(path, cfg)
    assert isinstance(policy, BatchPolicy) and policy.action_type == action_type
    states = sample_states(cfg, 4, 11)  # one per game of venv
    metrics = rollout(policy, cfg, states)
    _same_metrics(metrics, _first_episodes(venv, model, states, spg=2))
    # deterministic: a second play gives the same episodes
    _same_metrics(metrics, rollout(load_sb3_policy(path, cfg), cfg, states))


def test_game_model_round_trip_and_horizon(tmp_path) -> None:
    cfg = RelayConfig(n_agents=2, directional=True, horizon_factor=1.0)
    venv = game_vec_env(4, config=cfg, action_type="continuous", seed=1)
    model = _train(venv)
    path = save_sb3_model(model, tmp_path / "g.zip", VecMonitor(venv))  # through a wrapper
    meta = json.loads(meta_path(path).read_text())
    assert (meta["view"], meta["observation"], meta["scenario"]) == ("game", "global", "dir")
    policy = load_sb3_policy(path, cfg)
    states = sample_states(cfg, 4, 12)
    _same_metrics(rollout(policy, cfg, states), _first_episodes(venv, model, states, spg=1))
    # another horizon factor keeps the observation layout: accepted; T_max = ceil(1.5 * 45) = 68
    eval_cfg = RelayConfig(n_agents=2, directional=True, horizon_factor=1.5)
    m = rollout(load_sb3_policy(path, eval_cfg), eval_cfg, states)
    assert np.all(m["T_del"] <= 68)
    # config None: the training game (T_max = 45 for K = 2, C_time = 1)
    assert load_sb3_policy(path).config.max_steps == 45


def test_stochastic_actions_are_seeded(tmp_path) -> None:
    cfg = RelayConfig(n_agents=2, horizon_factor=1.0)
    venv = slot_vec_env(2, config=cfg, action_type="continuous", seed=0)
    path = save_sb3_model(_train(venv, 64), tmp_path / "s", venv)
    states = sample_states(cfg, 3, 5)

    def play(seed):
        return rollout(load_sb3_policy(path, cfg, deterministic=False, seed=seed), cfg, states)

    a, b, c = play(1), play(1), play(2)
    np.testing.assert_array_equal(a["D_tot"], b["D_tot"])
    assert not np.array_equal(a["D_tot"], c["D_tot"])
    det = rollout(load_sb3_policy(path, cfg), cfg, states)
    assert not np.array_equal(a["D_tot"], det["D_tot"])


def test_refuses_other_k_and_scenario(tmp_path) -> None:
    cfg = RelayConfig(n_agents=2, horizon_factor=1.0)
    venv = slot_vec_env(2, config=cfg, action_type="discrete", seed=0)
    path = save_sb3_model(_train(venv, 32), tmp_path / "k2", venv)
    with pytest.raises(ValueError, match=r"trained for K=2, requested K=3"):
        load_sb3_policy(path, RelayConfig(n_agents=3))
    with pytest.raises(ValueError, match=r"trained on scenario 'iso', requested 'dir'"):
        load_sb3_policy(path, RelayConfig(n_agents=2, directional=True))
    # a spec that does not describe the model's observation is refused at save time: for K = 2
    # (iso) the local view has 2 + 2 + 1 + 3 = 8 entries, MADDPG plus the global state
    # 2 * (K + 1) + K + (1 + 3 K) = 15
    wrong = ObservationSpec("slot", "maddpg", True, "discrete")
    with pytest.raises(ValueError, match=r"observes shape \(8,\).*has \(15,\)"):
        save_sb3_model(_train(venv, 32), tmp_path / "x", spec=wrong, config=cfg)
    with pytest.raises(ValueError, match="not a relay VecEnv"):
        save_sb3_model(_train(venv, 32), tmp_path / "y", object())
    with pytest.raises(ValueError, match="no metadata"):
        meta_path(path).unlink()
        load_sb3_policy(path, cfg)
    with pytest.raises(ValueError, match="does not exist"):
        load_sb3_policy(tmp_path / "missing.zip", cfg)
