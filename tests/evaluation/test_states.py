"""Evaluation states: the fixed sets (pinned values), and both CSV formats."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import InitialStates
from relay_gym.evaluation.states import (
    EVAL_BASE_SEED,
    FORMAT_REFERENCE,
    FORMAT_RELAY_GYM,
    evaluation_states,
    load_states,
    reference_header,
    relay_gym_header,
    sample_states,
    save_states,
)

REFERENCE_FILE = Path(__file__).resolve().parents[2] / ".." / "shared" / "reference"
REFERENCE_FILE = REFERENCE_FILE / "states_K3_first500.csv"


# ---------------------------------------------------------------------------- fixed sets
def _plain_numpy_state(seed: list[int], K: int, n: int, i: int) -> dict:
    """State i of a sample of n, re-derived with plain numpy from SPEC.md's distribution and the
    draw order documented in relay_gym.core.initial_states:
    R (n), u (n, K), angle (n, K), phi (n, K),
    jammer region (n), jammer point (n, 2), jammer heading offset (n). R_com = 1, sigma_j = 0.1,
    jammer area half-width 1.5."""
    rng = np.random.default_rng(seed)
    R_all = rng.uniform(K, K + 4, n)
    u = rng.uniform(size=(n, K))
    ang = rng.uniform(0, 2 * np.pi, (n, K))
    phi = rng.uniform(0, 2 * np.pi, (n, K))
    region = rng.uniform(size=n)
    ju = rng.uniform(size=(n, 2))
    offset = rng.uniform(-np.pi / 2, np.pi / 2, n)
    R = R_all[i]
    # drones: uniform on the disc B((R/2, 0), 0.6 R)
    pos = [
        (R / 2 + 0.6 * R * math.sqrt(u[i, k]) * math.cos(ang[i, k]),
         0.6 * R * math.sqrt(u[i, k]) * math.sin(ang[i, k]))
        for k in range(K)
    ]  # fmt: skip
    # jammer: the capsule is a 2 * 1.5 by R rectangle (area 3 R) plus a disc of radius 1.5
    # (area 2.25 pi) cut in halves at the two bases; pick a part by area
    w = 1.5
    if region[i] < 2 * w * R / (2 * w * R + math.pi * w * w):
        jx, jy = ju[i, 0] * R, (2 * ju[i, 1] - 1) * w
    else:
        rad, a = w * math.sqrt(ju[i, 0]), 2 * math.pi * ju[i, 1]
        jx, jy = rad * math.cos(a), rad * math.sin(a)
        if jx >= 0:
            jx += R
    heading = math.atan2(0 - jy, R / 2 - jx) + offset[i]
    return {
        "R": R,
        "pos": np.array(pos),
        "phi": phi[i],
        "jam": np.array([jx, jy]),
        "vel": 0.1 * np.array([math.cos(heading), math.sin(heading)]),
    }


@pytest.mark.parametrize("K", [1, 3, 9])
def test_fixed_set_matches_plain_numpy_rederivation(K):
    idx, states = evaluation_states(RelayConfig(n_agents=K))
    assert len(states) == 10_000 and np.array_equal(idx, np.arange(10_000))
    for i in (0, 1, 4321, 9999):
        want = _plain_numpy_state([EVAL_BASE_SEED, K, 0], K, 10_000, i)
        assert states.R[i] == pytest.approx(want["R"], rel=1e-14)
        np.testing.assert_allclose(states.agent_pos[i], want["pos"], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(states.agent_phi[i], want["phi"], rtol=1e-14)
        np.testing.assert_allclose(states.jammer_pos[i], want["jam"], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(states.jammer_vel[i], want["vel"], rtol=1e-12, atol=1e-12)


def test_fixed_set_pinned_literals():
    # The first draws of numpy's PCG64 stream for SeedSequence([20250101, K, 0]) are fixed across
    # machines and numpy versions. Literals made once with plain numpy:
    #   np.random.default_rng([20250101, 3, 0]).uniform(3, 7, 10000)[[0, 9999]]
    #   np.random.default_rng([20250101, 1, 0]).uniform(1, 5, 10000)[0]
    _, s3 = evaluation_states(RelayConfig(n_agents=3))
    _, s1 = evaluation_states(RelayConfig(n_agents=1))
    assert s3.R[0] == pytest.approx(PINNED_R3_FIRST, abs=1e-15)
    assert s3.R[9999] == pytest.approx(PINNED_R3_LAST, abs=1e-15)
    assert s1.R[0] == pytest.approx(PINNED_R1_FIRST, abs=1e-15)


PINNED_R3_FIRST = 3.4861856244351888
PINNED_R3_LAST = 5.586683600355527
PINNED_R1_FIRST = 2.7008544695173495


def test_prefix_and_blocks():
    cfg = RelayConfig(n_agents=2)
    _, full = evaluation_states(cfg)
    idx, part = evaluation_states(cfg, 37)
    assert np.array_equal(idx, np.arange(37))
    assert np.array_equal(part.agent_pos, full.agent_pos[:37])
    idx, longer = evaluation_states(cfg, 10_005)
    assert np.array_equal(longer.R[:10_000], full.R)
    # state 10,000 is state 0 of block 1, i.e. of default_rng([seed, K, 1])
    want = _plain_numpy_state([EVAL_BASE_SEED, 2, 1], 2, 10_000, 0)
    assert longer.R[10_000] == pytest.approx(want["R"], rel=1e-14)
    np.testing.assert_allclose(longer.agent_pos[10_000], want["pos"], rtol=1e-12)
    assert idx[-1] == 10_004


def test_set_does_not_depend_on_scenario_or_other_k():
    _, a = evaluation_states(RelayConfig(n_agents=4), 50)
    _, b = evaluation_states(RelayConfig(n_agents=4, directional=True, jammer=True), 50)
    for name in ("R", "agent_pos", "agent_phi", "jammer_pos", "jammer_vel"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    # another seed gives other states
    _, c = evaluation_states(RelayConfig(n_agents=4), 50, seed=1)
    assert not np.allclose(a.R, c.R)


def test_sample_states_uses_default_rng_of_seed():
    s = sample_states(RelayConfig(n_agents=2), 5, 7)
    # R is the first draw: U[2, 6] from default_rng(7)
    np.testing.assert_array_equal(s.R, np.random.default_rng(7).uniform(2, 6, 5))


@pytest.mark.parametrize("bad", [0, -3, 2.5, True])
def test_evaluation_states_refuses_bad_n(bad):
    with pytest.raises(ValueError, match="n must be"):
        evaluation_states(RelayConfig(), bad)


# ---------------------------------------------------------------------------- file formats
def _assert_same_states(a: InitialStates, b: InitialStates) -> None:
    for name in ("R", "agent_pos", "agent_phi", "jammer_pos", "jammer_vel"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_relay_gym_format_round_trip_is_exact(tmp_path):
    _, states = evaluation_states(RelayConfig(n_agents=3), 200)
    idx = np.arange(200) * 7 + 3
    path = tmp_path / "s.csv"
    save_states(path, states, idx)
    header = path.read_text().splitlines()[0]
    assert header == (
        "idx,K,R,agent1_x,agent1_y,agent1_phi,agent2_x,agent2_y,agent2_phi,agent3_x,agent3_y,"
        "agent3_phi,jammer_x,jammer_y,jammer_dx,jammer_dy"
    )
    loaded = load_states(path)
    assert loaded.format == FORMAT_RELAY_GYM and loaded.n_agents == 3
    assert np.array_equal(loaded.idx, idx)
    _assert_same_states(loaded.states, states)
    # and once more: the file written from the loaded states is byte-identical
    path2 = tmp_path / "s2.csv"
    save_states(path2, loaded.states, loaded.idx)
    assert path2.read_bytes() == path.read_bytes()


def test_relay_gym_format_line_by_hand(tmp_path):
    # one state written by hand, K = 1: idx 4, R = 2.5, drone (1, -0.5) phi 3, jammer (0.1, 0.2)
    # moving (0.06, -0.08)
    path = tmp_path / "one.csv"
    path.write_text(",".join(relay_gym_header(1)) + "\n4,1,2.5,1,-0.5,3,0.1,0.2,0.06,-0.08\n")
    f = load_states(path)
    assert f.idx.tolist() == [4] and f.n_agents == 1
    assert f.states.R.tolist() == [2.5]
    assert f.states.agent_pos.tolist() == [[[1.0, -0.5]]]
    assert f.states.agent_phi.tolist() == [[3.0]]
    assert f.states.jammer_pos.tolist() == [[0.1, 0.2]]
    assert f.states.jammer_vel.tolist() == [[0.06, -0.08]]


def _write_reference(path: Path, states: InitialStates, idx: np.ndarray) -> None:
    """The reference code's layout, written independently of relay_gym.evaluation.states."""
    K = states.n_agents
    with open(path, "w") as fh:
        fh.write(",".join(reference_header(K)) + "\n")
        for j in range(len(states)):
            R = states.R[j]
            vals = [R, 1.0, 0.6 * R, 0.0, 0.0, R, 0.0, *states.jammer_pos[j], *states.jammer_vel[j]]
            for k in range(K):
                vals += [*states.agent_pos[j, k], states.agent_phi[j, k]]
            vals += [0.1, 0.99]
            fh.write(f"{idx[j]}," + ",".join(repr(float(v)) for v in vals) + f",1,{K}\n")


def test_reference_format_round_trip_is_exact(tmp_path):
    _, states = evaluation_states(RelayConfig(n_agents=2), 50)
    idx = np.arange(1, 51)
    ref = tmp_path / "ref.csv"
    _write_reference(ref, states, idx)
    loaded = load_states(ref)
    assert loaded.format == FORMAT_REFERENCE and loaded.n_agents == 2
    assert loaded.params == {"r_com": 1.0, "sigma_j": 0.1, "gamma": 0.99}
    assert np.array_equal(loaded.idx, idx)
    _assert_same_states(loaded.states, states)
    # reference -> relay-gym format -> back: unchanged
    own = tmp_path / "own.csv"
    save_states(own, loaded.states, loaded.idx)
    again = load_states(own)
    assert np.array_equal(again.idx, idx)
    _assert_same_states(again.states, states)


@pytest.mark.skipif(not REFERENCE_FILE.exists(), reason="shared/reference is not present")
def test_public_reference_file():
    f = load_states(REFERENCE_FILE)
    assert f.format == FORMAT_REFERENCE and f.n_agents == 3 and len(f.idx) == 500
    assert f.idx[0] == 1 and f.idx[-1] == 500
    # first data line of the file, read by eye
    assert f.states.R[0] == 5.047286498801027
    assert f.states.agent_pos[0, 0].tolist() == [1.4052718867756009, 2.732395032468891]
    assert f.states.agent_phi[0, 0] == 2.57107400134529
    assert f.states.agent_pos[0, 2].tolist() == [3.907162832319438, -2.6049898534550557]
    assert f.states.jammer_pos[0].tolist() == [-0.6787106250370544, -0.8661260544546546]
    assert f.states.jammer_vel[0].tolist() == [0.09379464296344303, -0.0346780182732556]
    assert f.params == {"r_com": 1.0, "sigma_j": 0.1, "gamma": 0.99}


# ---------------------------------------------------------------------------- refusals
GOOD_HEADER = ",".join(relay_gym_header(1))
GOOD_LINE = "0,1,2.5,1,-0.5,3,0.1,0.2,0.06,-0.08"


@pytest.mark.parametrize(
    "text, match",
    [
        ("", "empty file"),
        (GOOD_HEADER + "\n", "no states"),
        ("a,b,c\n1,2,3\n", "unknown header"),
        (GOOD_HEADER.replace("agent1_phi", "agent1_theta") + "\n" + GOOD_LINE, "agent1_theta"),
        (GOOD_HEADER.replace(",jammer_dy", "") + "\n" + GOOD_LINE[:-6], "header does not match"),
        (GOOD_HEADER + "\n" + GOOD_LINE + ",7\n", "11 fields"),
        (GOOD_HEADER + "\n" + GOOD_LINE.replace("2.5", "abc") + "\n", "not a number"),
        (GOOD_HEADER + "\n" + GOOD_LINE.replace("2.5", "nan") + "\n", "non-finite"),
        (GOOD_HEADER + "\n" + GOOD_LINE.replace("0,1,", "0,2,", 1) + "\n", "column 'K'"),
        (GOOD_HEADER + "\n" + GOOD_LINE + "\n" + GOOD_LINE + "\n", "unique"),
        (GOOD_HEADER + "\n" + GOOD_LINE.replace("0,1,", "0.5,1,", 1) + "\n", "integers"),
        (GOOD_HEADER + "\n" + GOOD_LINE.replace("2.5", "-2.5") + "\n", "'R' must be > 0"),
    ],
)
def test_refuses_bad_relay_gym_files(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_states(path)


def test_refuses_reference_file_with_moved_bases(tmp_path):
    _, states = evaluation_states(RelayConfig(n_agents=1), 3)
    ref = tmp_path / "ref.csv"
    _write_reference(ref, states, np.arange(3))
    lines = ref.read_text().splitlines()
    fields = lines[2].split(",")
    fields[6] = repr(float(fields[6]) + 1.0)  # p_rx_x != R
    lines[2] = ",".join(fields)
    ref.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="receiver at"):
        load_states(ref)


def test_refuses_missing_file(tmp_path):
    with pytest.raises(ValueError, match="cannot be read"):
        load_states(tmp_path / "nope.csv")
