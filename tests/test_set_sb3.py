"""The SB3 set features extractor: one state dict for the slot policies of every K."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402

from relay_gym import slot_vec_env  # noqa: E402
from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.training.set_sb3 import set_policy_kwargs  # noqa: E402


def _model(K: int) -> PPO:
    venv = slot_vec_env(2, n_agents=K, observation="set", action_type="discrete", seed=0)
    kwargs = set_policy_kwargs(RelayConfig(n_agents=K), hidden=8, embed=8)
    return PPO("MlpPolicy", venv, n_steps=8, batch_size=8, policy_kwargs=kwargs, device="cpu")


def test_state_dict_is_the_same_at_every_k() -> None:
    m3, m7 = _model(3), _model(7)
    sd3 = m3.policy.state_dict()
    shapes7 = {k: tuple(v.shape) for k, v in m7.policy.state_dict().items()}
    assert {k: tuple(v.shape) for k, v in sd3.items()} == shapes7
    m7.policy.load_state_dict(sd3)  # the K = 3 weights run at K = 7
    obs = m7.get_env().reset()
    actions, _ = m7.predict(obs, deterministic=True)
    assert actions.shape == (14,) and np.all((actions >= 0) & (actions < 9))
    m3.learn(16)  # it trains


def test_refuses_rows_of_another_kind() -> None:
    venv = slot_vec_env(2, n_agents=3, observation="local", seed=0)
    with pytest.raises(ValueError, match="not set rows"):
        PPO("MlpPolicy", venv, policy_kwargs=set_policy_kwargs(RelayConfig(n_agents=3)))
