"""The budget derived from the executed baseline at x# (SPEC.md, "Budget")."""

import numpy as np
import pytest

from relay_gym.baseline.derived_budget import (
    derived_budget,
    derived_budget_coefficients,
    dimensioning_samples,
    resolve_budget,
)
from relay_gym.core.budget import budget_values
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import sample_initial_states
from relay_gym.envs.env import RelayEnv

G = 0.99


def _k1_sample(full_out: int, part: float, full_back: int) -> float:
    """gamma^-T sum_t gamma^t |dp_t|^2 for full_out steps of 0.2, one of ``part``, then
    full_back steps of 0.2 (T = full_out + 1 + full_back)."""
    steps = [0.2] * full_out + [part] + [0.2] * full_back
    T = len(steps)
    return sum(G**t * d * d for t, d in enumerate(steps)) / G**T


def test_k1_samples_by_hand(monkeypatch):
    monkeypatch.setenv("RELAY_GYM_NO_DISK_CACHE", "1")
    # K = 1, x# = (1.1 R, 0). R = 3: 2.3 to the retrieval point (1, 0) = 11 steps of 0.2 and one
    # of 0.1; then 1.0 to (2, 0) = 5 steps; T = 17.  R = 5: 4.5 = 22 + 0.1, then 3.0 = 15 steps.
    got = dimensioning_samples(RelayConfig(n_agents=1), np.array([3.0, 5.0]))
    assert got[0] == pytest.approx(_k1_sample(11, 0.1, 5), rel=1e-9)
    assert got[1] == pytest.approx(_k1_sample(22, 0.1, 15), rel=1e-9)


def test_close_to_the_table_where_the_plans_agree(monkeypatch):
    monkeypatch.setenv("RELAY_GYM_NO_DISK_CACHE", "1")
    # SPEC check values: budget(5; 1) = 1.8606, budget(9; 9) = 13.7359 (table); the derived
    # budget is within 1 % and 10 % of them (see notes/README_baseline.md for the full table).
    assert derived_budget(RelayConfig(n_agents=1), np.array(5.0)) == pytest.approx(1.8606, rel=0.01)
    assert derived_budget(RelayConfig(n_agents=9), np.array(9.0)) == pytest.approx(13.7359, rel=0.1)


def test_budget_config_choice_uses_the_resolved_coefficients(monkeypatch):
    monkeypatch.setenv("RELAY_GYM_NO_DISK_CACHE", "1")
    unresolved = RelayConfig(n_agents=3, budget="derived")
    # the engine's budget needs numbers: an unresolved derived budget is refused, saying how
    with pytest.raises(ValueError, match="resolve_budget"):
        budget_values(unresolved, 3.0)
    with pytest.raises(ValueError, match="resolve_budget"):
        one = sample_initial_states(unresolved, 1, np.random.default_rng(0))
        RelayEngine(unresolved, 1).reset(one)
    cfg = resolve_budget(unresolved)
    a, b, c = derived_budget_coefficients(unresolved)
    assert cfg.budget_coefficients == (a, b, c)
    R = np.array([3.0, 5.0, 7.0])
    assert np.allclose(budget_values(cfg, R), a * R * R + b * R + c)
    # the budget grows with R over [K, K + 4] (more flying), and it works beyond the table
    assert np.all(np.diff(budget_values(cfg, R)) > 0)
    big = resolve_budget(RelayConfig(n_agents=22, budget="derived"))
    assert budget_values(big, np.array(24.0)) > budget_values(RelayConfig(n_agents=20), 24.0)
    # coefficients belong to budget="derived" only, and must be three finite numbers
    with pytest.raises(ValueError, match="budget_coefficients"):
        RelayConfig(budget_coefficients=(1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="budget_coefficients"):
        RelayConfig(budget="derived", budget_coefficients=(1.0, float("nan"), 3.0))


def test_views_resolve_the_derived_budget_when_built(monkeypatch):
    monkeypatch.setenv("RELAY_GYM_NO_DISK_CACHE", "1")
    env = RelayEnv(n_agents=2, budget="derived")
    assert env.config.budget_coefficients == derived_budget_coefficients(env.config)


def test_depends_on_sigma_p(monkeypatch):
    monkeypatch.setenv("RELAY_GYM_NO_DISK_CACHE", "1")
    # half the step length: twice the steps of a quarter of the squared length each, so the
    # undiscounted squared motion halves (discounting makes it a little more than half)
    slow = derived_budget(RelayConfig(n_agents=1, sigma_p=0.1), np.array(5.0))
    fast = derived_budget(RelayConfig(n_agents=1), np.array(5.0))
    assert 0.5 * fast < slow < 0.8 * fast
