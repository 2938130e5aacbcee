"""Baseline fallback: a failing policy turns into baseline-level success; a delivering one is
unchanged; the takeover step is the last one that delivers (checked by stepping by hand)."""

from __future__ import annotations

import numpy as np
import pytest

from relay_gym.baseline import BaselinePolicy
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import initial_state_from_dict
from relay_gym.core.policy import PassivePolicy
from relay_gym.core.rollout import rollout
from relay_gym.evaluation.fallback import fallback_name, fallback_rollout
from relay_gym.evaluation.states import sample_states


def _passive_then_baseline(config: RelayConfig, states, s: int) -> dict:
    """By hand: s steps of standing still, then the baseline plans and plays to the end."""
    n = len(states)
    engine = RelayEngine(config, n)
    engine.reset(states)
    zeros = np.zeros((n, config.n_agents, 2))
    for _ in range(s):
        engine.step(zeros, np.zeros((n, config.n_agents)) if config.directional else None)
    base = BaselinePolicy(config)
    base.reset_batch(engine, np.arange(n))
    while engine.active.any():
        a = base.act_batch(engine)
        engine.step(config.sigma_p * a[..., :2], config.sigma_phi * a[..., 2] if config.directional
                    else None)  # fmt: skip
    return engine.episode_metrics()


@pytest.mark.parametrize("scenario", [{}, {"directional": True, "jammer": True}])
def test_passive_with_fallback_delivers_everywhere(scenario) -> None:
    cfg = RelayConfig(n_agents=2, **scenario)
    states = sample_states(cfg, 12, 3)
    alone = rollout(PassivePolicy(), cfg, states)
    assert alone["success"].mean() < 0.5  # standing still rarely delivers
    base = rollout(BaselinePolicy(cfg), cfg, states)
    assert base["success"].all()
    r = fallback_rollout(PassivePolicy(), cfg, states, search="scan")
    assert r.metrics["success"].all()  # baseline-level success: 100%
    np.testing.assert_array_equal(r.own_metrics["success"], alone["success"])
    np.testing.assert_array_equal(r.rescued, ~alone["success"])
    # standing still costs nothing, so the combined D_tot is the baseline's path after takeover;
    # and waiting s steps before the baseline starts, the delivery comes at step >= s + 1
    rescued = np.flatnonzero(r.rescued)
    assert np.all(r.metrics["T_del"][rescued] >= r.takeover_step[rescued] + 1)
    assert np.all(r.metrics["T_del"] <= cfg.max_steps)
    # the takeover step of each rescued state, replayed by hand: s delivers, s + 1 does not
    for g in rescued[:4]:
        one = states.subset(g)
        s = int(r.takeover_step[g])
        at = _passive_then_baseline(cfg, one, s)
        assert at["success"][0]
        np.testing.assert_allclose(at["V"][0], r.metrics["V"][g], rtol=1e-12)
        assert at["T_del"][0] == r.metrics["T_del"][g]
        assert not _passive_then_baseline(cfg, one, s + 1)["success"][0]
    # bisection finds a delivering takeover step too, verified by the same replay
    b = fallback_rollout(PassivePolicy(), cfg, states)
    assert b.metrics["success"].all()
    for g in rescued[:2]:
        assert _passive_then_baseline(cfg, states.subset(g), int(b.takeover_step[g]))["success"][0]
    # when="start": the failing states get the baseline's own episode
    st = fallback_rollout(PassivePolicy(), cfg, states, when="start")
    np.testing.assert_allclose(st.metrics["V"][rescued], base["V"][rescued], rtol=1e-12)


def test_delivering_policy_is_unchanged() -> None:
    cfg = RelayConfig(n_agents=2)
    states = sample_states(cfg, 6, 4)
    own = rollout(BaselinePolicy(cfg), cfg, states)
    r = fallback_rollout(BaselinePolicy(cfg), cfg, states)
    assert np.all(r.takeover_step == -1) and r.n_replays == 0
    for k in ("success", "T_del", "D_tot", "V"):
        np.testing.assert_array_equal(r.metrics[k], own[k])


def test_trivial_state_keeps_the_passive_episode() -> None:
    # R = 1.5, drones at (0.75, 0) and (0.75, 0.5): both within R_com of the sender, so both hold
    # the message after step 1 and drone 0 (0.75 from the receiver) delivers at step 2; nobody
    # moves: D_tot = 0, V = gamma^2 budget(1.5; 2) with the table budget
    # 0.008563631604393761 * 2.25 + 0.2630189822526008 * 1.5 + 0.5842598858548388.
    cfg = RelayConfig(n_agents=2)
    state = initial_state_from_dict(cfg, {"R": 1.5, "agent_pos": [[0.75, 0.0], [0.75, 0.5]]})
    budget = 0.008563631604393761 * 2.25 + 0.2630189822526008 * 1.5 + 0.5842598858548388
    r = fallback_rollout(PassivePolicy(), cfg, state)
    assert r.takeover_step.tolist() == [-1]
    assert r.metrics["T_del"].tolist() == [2] and r.metrics["D_tot"].tolist() == [0.0]
    assert r.metrics["V"][0] == pytest.approx(0.99**2 * budget, rel=1e-12)


def test_bad_input() -> None:
    states = sample_states(RelayConfig(n_agents=1), 2, 0)
    with pytest.raises(ValueError, match="noise"):
        fallback_rollout(PassivePolicy(), RelayConfig(n_agents=1, noise_pos=0.1), states)
    with pytest.raises(ValueError, match="search"):
        fallback_rollout(PassivePolicy(), RelayConfig(n_agents=1), states, search="linear")
    with pytest.raises(ValueError, match="when"):
        fallback_rollout(PassivePolicy(), RelayConfig(n_agents=1), states, when="early")
    assert fallback_name("ppo.zip") == "ppo.zip+fallback"


def test_fallback_rows_label_both_episodes() -> None:
    from relay_gym.evaluation.fallback import fallback_rows

    cfg = RelayConfig(n_agents=1)
    states = sample_states(cfg, 3, 9)
    rows = fallback_rows("passive", PassivePolicy(), cfg, np.array([5, 6, 7]), states)
    keys = [k for k, _ in rows]
    assert keys[:3] == [("iso", 1, "passive", i) for i in (5, 6, 7)]
    assert keys[3:] == [("iso", 1, "passive+fallback", i) for i in (5, 6, 7)]
    # every fallback row is a delivered episode (success column = 1)
    assert all(line.split(",")[5] == "1" for _, line in rows[3:])
