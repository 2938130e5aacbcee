"""``module:callable`` policies: loading, seeding, and the errors for bad specs."""

from __future__ import annotations

import numpy as np
import pytest

from relay_gym.core.config import RelayConfig
from relay_gym.core.rollout import rollout
from relay_gym.evaluation.entry_points import is_entry_point, load_entry_point
from relay_gym.evaluation.states import sample_states

HELPERS = "tests.entry_point_policies"


def test_loads_and_plays_an_entry_point() -> None:
    cfg = RelayConfig(n_agents=1, horizon_factor=1.0)
    policy = load_entry_point(f"{HELPERS}:make_east", cfg, seed=7)
    assert policy.seed == 7  # the factory takes seed=, so it gets the policy seed
    states = sample_states(cfg, 3, 1)
    m = rollout(policy, cfg, states)
    # one drone moving sigma_p = 0.2 per step: D_tot = 0.2 * T_del for every episode
    np.testing.assert_allclose(m["D_tot"], 0.2 * m["T_del"])
    passive = load_entry_point(f"{HELPERS}:make_passive", cfg, seed=7)  # takes no seed: not given
    assert passive.action_type == "continuous"


def test_spec_syntax() -> None:
    assert is_entry_point("a.b:c") and is_entry_point("pkg:Cls.make")
    assert not is_entry_point("baseline") and not is_entry_point("models/ppo.zip")


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("no_colon", "expected 'module:callable'"),
        ("a:b:c", "expected 'module:callable'"),
        ("relay_gym.no_such_module:make", "cannot import module 'relay_gym.no_such_module'"),
        (f"{HELPERS}:missing", "has no attribute 'missing'"),
        (f"{HELPERS}:NOT_CALLABLE", "not callable"),
        (f"{HELPERS}:make_not_a_policy", "does not implement the BatchPolicy protocol"),
        (f"{HELPERS}:Factories.bad_action_type", "action_type is 'joystick'"),
    ],
)
def test_bad_entry_points(spec: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        load_entry_point(spec, RelayConfig(n_agents=2))


def test_resolve_policy_by_kind() -> None:
    from relay_gym.core.policy import PassivePolicy
    from relay_gym.evaluation.entry_points import resolve_policy

    cfg = RelayConfig(n_agents=1)
    assert isinstance(resolve_policy("passive", cfg), PassivePolicy)
    assert resolve_policy(f"{HELPERS}:make_east", cfg, seed=3).seed == 3
    with pytest.raises(ValueError, match="does not exist"):
        resolve_policy("no/such/model.zip", cfg)
    with pytest.raises(ValueError, match="allowed"):
        resolve_policy("no_such_policy", cfg)
