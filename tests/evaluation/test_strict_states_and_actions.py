"""Explicit initial states are checked against SPEC.md, and huge actions are scaled without
overflow (issue 9, items 8, 9 and the jammer KeyError of 11).

SPEC.md: the jammer starts in its area C (within 1.5 R_com of the segment [p_s, p_r]) and moves
sigma_j per step (a still jammer, speed 0, is allowed for hand-made tests; faster is not); R > 0;
K drones; finite numbers. Step 1: dp is scaled onto the ball of radius sigma_p if longer, so any
finite action moves a drone at most sigma_p and at least as far as the ball allows in its direction.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from relay_gym import RelayEnv
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import initial_state_from_dict
from relay_gym.evaluation import cli as eval_cli
from relay_gym.evaluation.states import relay_gym_header

GOOD = {"R": 3.0, "agent_pos": [[1.0, 0.5]], "jammer_pos": [1.5, 1.0], "jammer_vel": [0.1, 0.0]}


@pytest.mark.parametrize(
    "change, field",
    [
        ({"jammer_pos": [2.0, 10.0]}, "jammer_pos"),  # 10 above the segment: outside C
        ({"jammer_pos": [1e6, 1e6]}, "jammer_pos"),
        ({"jammer_pos": [-1.6, 0.0]}, "jammer_pos"),  # 1.6 behind the sender
        ({"jammer_pos": [4.0, 1.2]}, "jammer_pos"),  # sqrt(1 + 1.44) = 1.56 from the receiver
        ({"jammer_vel": [100.0, 0.0]}, "jammer_vel"),  # faster than sigma_j = 0.1
        ({"jammer_vel": [0.08, 0.08]}, "jammer_vel"),  # length 0.113 > 0.1
        ({"R": 0.0}, "R"),
        ({"agent_pos": [[1.0, 0.5], [2.0, 0.0]]}, "agent_pos"),  # two drones for K = 1
        ({"agent_pos": [[np.nan, 0.5]]}, "agent_pos"),
    ],
)
def test_an_explicit_state_outside_spec_is_refused_naming_the_field(change, field):
    env = RelayEnv(n_agents=1, jammer=True)
    env.reset(seed=0)
    before = env.engine.snapshot()
    with pytest.raises(ValueError, match=field):
        env.reset(options={"state": {**GOOD, **change}})
    after = env.engine.snapshot()
    assert all(np.array_equal(before[k], after[k]) for k in before)  # nothing changed
    env.reset(options={"state": GOOD})  # still usable
    assert env.engine.jam_pos[0].tolist() == [1.5, 1.0]


@pytest.mark.parametrize(
    "jammer_pos, jammer_vel",
    [
        ([-1.5, 0.0], [0.1, 0.0]),  # exactly on the edge of C at the sender
        ([1.5, -1.5], [0.0, -0.1]),  # exactly on the edge above the middle
        ([4.5, 0.0], [0.06, 0.08]),  # on the edge behind the receiver; speed exactly 0.1
        ([0.7, 1.0], [0.0, 0.0]),  # a still jammer
    ],
)
def test_states_on_the_edge_of_spec_are_accepted(jammer_pos, jammer_vel):
    cfg = RelayConfig(n_agents=1, jammer=True)
    state = initial_state_from_dict(cfg, {**GOOD, "jammer_pos": jammer_pos,
                                          "jammer_vel": jammer_vel})  # fmt: skip
    assert state.jammer_pos[0].tolist() == jammer_pos


def test_without_jammer_the_jammer_fields_are_not_checked_but_must_come_in_pairs():
    cfg = RelayConfig(n_agents=1)  # no jammer: its fields are ignored
    far = initial_state_from_dict(cfg, {**GOOD, "jammer_pos": [1e6, 1e6], "jammer_vel": [5, 5]})
    assert far.jammer_pos[0].tolist() == [1e6, 1e6]
    with pytest.raises(ValueError, match="jammer_vel") as exc:
        initial_state_from_dict(cfg, {"R": 3.0, "agent_pos": [[1.0, 0.5]], "jammer_pos": [1, 1]})
    assert "both" in str(exc.value)


def test_a_state_file_with_a_jammer_outside_c_is_refused_for_jammed_scenarios(tmp_path, capsys):
    path = tmp_path / "states.csv"
    path.write_text(
        ",".join(relay_gym_header(1)) + "\n"
        "10,1,2.0,1.0,0.0,0.0,1.0,0.5,0.1,0.0\n"  # jammer (1, 0.5): inside C
        "11,1,3.0,1.5,5.0,0.0,2.0,10.0,0.1,0.0\n"  # jammer (2, 10): outside C
    )
    out = tmp_path / "run"
    argv = ["--policy", "passive", "--no-baseline", "--states", path, "--no-progress"]
    argv = [str(a) for a in argv]
    with pytest.raises(SystemExit) as exc:
        eval_cli.main(argv + ["--scenario", "iso-jam", "--out", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "idx 11" in err and "jammer_pos" in err and "Traceback" not in err
    assert not (out / "results.csv").exists()
    # the jammer plays no part in the jammer-free scenarios: the same file is fine there
    assert eval_cli.main(argv + ["--scenario", "iso", "--out", str(tmp_path / "iso")]) == 0


# ------------------------------------------------------------------ 9. huge actions
@pytest.mark.parametrize("size", [1.5, 1e150, 1e155, 1e160, 1e300, 1.7e308])
def test_a_huge_action_moves_sigma_p_in_its_direction(size):
    # a = (size, 0): the request is longer than the ball, so the drone moves sigma_p = 0.2 in +x;
    # the step costs c_pos * 0.2^2 = 0.02, and D_tot grows by 0.2
    env = RelayEnv(n_agents=1)
    env.reset(options={"state": {"R": 6.0, "agent_pos": [[3.0, 2.0]]}})
    _, reward, _, _, info = env.step(np.array([[size, 0.0]]))
    assert env.engine.pos[0, 0].tolist() == pytest.approx([3.2, 2.0], abs=1e-12)
    assert reward == pytest.approx(-0.02, abs=1e-15)
    assert env.engine.path_length[0] == pytest.approx(0.2, abs=1e-15)


@pytest.mark.parametrize("dp", [(1e160, -1e160), (-3e200, 4e200), (1e308, 1e308)])
def test_the_engine_scales_huge_displacements_without_overflow(dp):
    engine = RelayEngine(RelayConfig(n_agents=1), 1)
    engine.reset(initial_state_from_dict(engine.config, {"R": 6.0, "agent_pos": [[3.0, 2.0]]}))
    result = engine.step(np.array([[dp]], dtype=np.float64))
    norm = math.hypot(*dp)
    want = (3.0 + 0.2 * dp[0] / norm, 2.0 + 0.2 * dp[1] / norm)
    assert engine.pos[0, 0].tolist() == pytest.approx(want, abs=1e-12)
    assert result.cost[0] == pytest.approx(0.5 * 0.2**2, abs=1e-15)


def test_the_decoder_keeps_a_huge_action_finite_when_sigma_p_times_it_overflows():
    # sigma_p = 2: 2 * 1.7e308 overflows; the clip makes any longer request a move of length 2
    from relay_gym.core.actions import ActionDecoder

    cfg = RelayConfig(n_agents=2, sigma_p=2.0, directional=True)
    dp, dphi = ActionDecoder(cfg, "continuous").decode(
        np.array([[[1.7e308, -1.7e308, 1e300], [0.5, 0.0, -3.0]]]), 1
    )
    np.testing.assert_allclose(dp[0], [[math.sqrt(2), -math.sqrt(2)], [1.0, 0.0]], atol=1e-12)
    assert dphi[0].tolist() == pytest.approx([math.pi / 8, -math.pi / 8], abs=1e-15)
