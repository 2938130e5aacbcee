"""The planner (relay_gym.planner): delivery everywhere, never below the baseline, the paired
gain, a hand-worked K = 1 state, mid-game takeover, noise, and --fallback planner in relay-eval."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from relay_gym.baseline import BaselinePolicy
from relay_gym.core.actions import ActionDecoder
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import (
    InitialStates,
    dimensioning_states,
    sample_initial_states,
)
from relay_gym.core.rollout import play, rollout
from relay_gym.evaluation import cli as eval_cli
from relay_gym.evaluation.policies import make_policy
from relay_gym.evaluation.states import evaluation_states
from relay_gym.planner import PlannerPolicy
from tests.helpers import GAMMA

# SPEC.md's budget table, K = 1: budget(R) = a R^2 + b R + c
A1, B1, C1 = 0.008064426708540176, 0.24227644166893686, 0.447558811375325


def _both(config: RelayConfig, states: InitialStates) -> tuple[dict, dict, PlannerPolicy]:
    """(baseline metrics, planner metrics, the planner) on the same states."""
    base = rollout(BaselinePolicy(config), config, states)
    planner = PlannerPolicy(config)
    engine = RelayEngine(config, len(states))
    engine.reset(states)
    play(planner, engine)
    return base, engine.episode_metrics(), planner


def _edge_states(config: RelayConfig, rng: np.random.Generator) -> InitialStates:
    """R at both ends of U[K, K + 4] and every drone on the edge of the disc B(p_c, 0.6 R)
    (radius exactly 0.6 R), at random angles; jammer and antennas as sampled."""
    base = sample_initial_states(config, 40, rng)
    K = config.n_agents
    R = np.repeat([float(K), float(K + 4)], 20)
    ang = rng.uniform(0.0, 2 * np.pi, (40, K))
    pos = np.stack([0.5 * R[:, None] + 0.6 * R[:, None] * np.cos(ang),
                    0.6 * R[:, None] * np.sin(ang)], axis=-1)  # fmt: skip
    return InitialStates(R, pos, base.agent_phi, base.jammer_pos, base.jammer_vel)


# (K, random states): a few thousand per scenario in all, more where a game is cheap
DELIVERY_CASES = [(1, 1500), (2, 800), (3, 600), (6, 200), (9, 60)]


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_delivers_everywhere_and_never_below_the_baseline(scenario) -> None:
    # SPEC.md: delivery within T_max, executed in the engine; the issue: V >= the baseline's V
    # in every state (the baseline is one of the planner's candidates)
    rng = np.random.default_rng([13, list(SCENARIOS).index(scenario)])
    for K, n in DELIVERY_CASES:
        config = RelayConfig.for_scenario(scenario, n_agents=K)
        R = np.linspace(K, K + 4, 9)
        states = InitialStates.concatenate(
            [
                sample_initial_states(config, n, rng),
                _edge_states(config, rng),
                dimensioning_states(config, R),
            ]
        )
        base, got, planner = _both(config, states)
        assert got["success"].all(), (scenario, K, np.flatnonzero(~got["success"]))
        assert (got["T_del"] <= config.max_steps).all()
        assert (got["V"] >= base["V"] - 1e-12).all(), (scenario, K)
        # the live episode is the scored one (deterministic game, same actions)
        assert np.array_equal(got["V"], planner.scored_V)


@pytest.mark.parametrize("scenario", ["iso-jam", "dir", "dir-jam", "iso"])
def test_paired_gain_on_fixed_states(scenario) -> None:
    # the target: +3 % mean V over the baseline at K >= 3 where the baseline's rules are
    # crude; more than nothing in the isotropic jammer-free game
    K = 3
    _, states = evaluation_states(RelayConfig(n_agents=K), 150)
    config = RelayConfig.for_scenario(scenario, n_agents=K)
    base, got, _ = _both(config, states)
    gain = got["V"].mean() / base["V"].mean() - 1.0
    assert gain >= (0.03 if scenario != "iso" else 0.005), gain


def test_k1_state_by_hand_slower_flight_wins() -> None:
    # K = 1, isotropic, R = 3, drone at (1, 0), at distance 1 of the sender: step 1 it gets the
    # message where it is (SINR 1 >= 1). It must then come within R_com of the receiver: fly
    # 1.0 along x. budget(3; 1) = 9 a + 3 b + c.
    # Baseline (sigma_p = 0.2): 5 steps of 0.2 (t = 1..5), delivered at T = 6;
    # V = g^6 B - 0.5 * 0.04 * sum_{t=1..5} g^t.
    # Slower candidates (critical-path speed v): ceil(1 / v) steps, the last one shortened:
    # v = 0.14 (0.7 sigma_p): 7 x 0.14 + 0.02, T = 9;
    # v = 0.8 v*, v* = sqrt((1 - g) B / c_pos): the same count, 7 x v + (1 - 7 v), T = 9.
    # The planner plays the best of them: V = max.
    B = 9 * A1 + 3 * B1 + C1
    g = GAMMA

    def value(v: float) -> float:
        n_full = int(np.ceil(1.0 / v - 1e-9)) - 1
        steps = [v] * n_full + [1.0 - n_full * v]
        cost = sum(g ** (1 + t) * 0.5 * s * s for t, s in enumerate(steps))
        return g ** (1 + len(steps)) * B - cost

    v_star = np.sqrt((1 - g) * B / 0.5)
    expected = max(value(0.2), value(0.14), value(0.8 * v_star))
    assert expected > value(0.2) + 1e-3  # slower flight pays here
    config = RelayConfig(n_agents=1)
    states = InitialStates(np.array([3.0]), np.array([[[1.0, 0.0]]]), np.zeros((1, 1)),
                           np.array([[1.5, 1e6]]), np.zeros((1, 2)))  # fmt: skip
    base, got, _ = _both(config, states)
    assert base["V"][0] == pytest.approx(value(0.2), abs=1e-9)
    assert got["V"][0] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("scenario", ["iso-jam", "dir-jam"])
def test_takes_over_mid_game_with_holders(scenario) -> None:
    # the fallback replays from mid-game snapshots: from the baseline's state after 8 steps
    # (some drones already hold the message, costs already paid) the planner still delivers
    # and does at least as well as the baseline from there
    config = RelayConfig.for_scenario(scenario, n_agents=4)
    states = sample_initial_states(config, 120, np.random.default_rng(5))
    engine = RelayEngine(config, len(states))
    engine.reset(states)
    policy = BaselinePolicy(config)
    policy.reset_batch(engine, np.arange(len(states)))
    decoder = ActionDecoder(config, "continuous")
    for _ in range(8):
        engine.step(*decoder.decode(policy.act_batch(engine), len(states)))
    snap = engine.snapshot()
    live = snap["w"] == 0
    assert engine.holds[live].any(axis=1).mean() > 0.3  # mid-game: holders exist
    results = {}
    for name, pol in (("baseline", BaselinePolicy(config)), ("planner", PlannerPolicy(config))):
        eng = RelayEngine(config, len(states))
        eng.restore(snap)
        play(pol, eng)
        results[name] = eng.episode_metrics()
    assert results["planner"]["success"].all()
    assert (results["planner"]["V"] >= results["baseline"]["V"] - 1e-12).all()


def test_with_noise_plays_the_baseline_rules() -> None:
    # with transition noise a scored episode is no promise: the planner uses the baseline's
    # closed-loop rules, so with the same noise draws it plays the baseline's episodes
    config = RelayConfig.for_scenario("dir-jam", n_agents=3, noise_pos=0.01, noise_phi=0.01)
    states = sample_initial_states(config, 50, np.random.default_rng(2))
    base = rollout(BaselinePolicy(config), config, states, rng=np.random.default_rng(9))
    got = rollout(PlannerPolicy(config), config, states, rng=np.random.default_rng(9))
    assert np.array_equal(base["V"], got["V"])


def test_registered_in_the_harness() -> None:
    config = RelayConfig(n_agents=2)
    assert isinstance(make_policy("planner", config), PlannerPolicy)


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_fallback_planner_through_relay_eval(tmp_path) -> None:
    # --fallback planner: the passive policy never delivers in these states, so the planner
    # takes over in every one of them and delivers within T_max
    out = tmp_path / "run"
    argv = ["--policy", "passive", "--fallback", "planner", "--scenario", "iso", "dir-jam",
            "--agents", "3", "--n-states", "40", "--out", str(out), "--no-progress"]  # fmt: skip
    assert eval_cli.main(argv) == 0
    rows = _read_csv(out / "results.csv")
    by_label: dict[str, list] = {}
    for r in rows:
        by_label.setdefault(r["policy"], []).append(r)
    assert sorted(by_label) == ["baseline", "passive", "passive+fallback"]
    assert len(by_label["passive+fallback"]) == 2 * 40
    assert all(r["success"] == "1" for r in by_label["passive+fallback"])
    assert all(int(r["T_del"]) <= 78 for r in by_label["passive+fallback"])  # T_max(K=3)
    assert json.loads((out / "run.json").read_text())["identity"]["fallback"] == "planner"
