"""Gain, SINR and link test against values worked out by hand from SPEC.md."""

import math

import numpy as np
import pytest

from relay_gym.core.comms import array_gain, link_succeeds, sinr, wrap_angle


@pytest.mark.parametrize(
    "theta, expected",
    [
        (0.0, 2.0),  # 2 |cos(0)| = 2
        # 2 |cos(pi sin(pi/3) / 2)| = 2 cos(1.3603495) = 2 sin(pi/2 - 1.3603495) = 2 sin(0.2104468)
        # = 2 * 0.2088969
        (math.pi / 3, 0.4177937),
        (-math.pi / 3, 0.4177937),  # symmetric
        (math.pi / 2, 0.0),  # 2 cos(pi / 2) = 0
        (2.0, 0.0),  # behind the array: 0
        (-3.0, 0.0),
    ],
)
def test_two_element_gain(theta, expected):
    assert array_gain(np.array(theta), 2) == pytest.approx(expected, abs=1e-7)


def test_other_array_sizes():
    # L = 1: isotropic in front, nothing behind; L = 3 on boresight: |1 + 1 + 1| = 3.
    assert array_gain(np.array([0.3, 2.0]), 1).tolist() == [1.0, 0.0]
    assert array_gain(np.array(0.0), 3) == pytest.approx(3.0)
    # L = 3 at sin(theta) = 1/2 (theta = pi/6): |1 + e^{j pi/3} + e^{j 2pi/3}|
    # = |1 + (0.5 + 0.866j) + (-0.5 + 0.866j)| = |1 + 1.732j| = 2
    assert array_gain(np.array(math.pi / 6), 3) == pytest.approx(2.0)


def test_wrap_angle_range():
    assert wrap_angle(np.array(math.pi)) == pytest.approx(-math.pi)  # [-pi, pi)
    assert wrap_angle(np.array(3 * math.pi / 2)) == pytest.approx(-math.pi / 2)


def test_isotropic_and_jammed_sinr():
    assert sinr(1.0, 0.25) == pytest.approx(4.0)  # 1 / 0.5^2
    # d = 1, d_j = 1, C_jam = 3: 1 / (1 * (1 + 3)) = 0.25
    assert sinr(1.0, 1.0, jam_dist2=1.0, c_jam=3.0) == pytest.approx(0.25)
    # d_j = 2: factor 1 + 3/4 = 1.75, d = 0.7: 1 / (0.49 * 1.75) = 1.16618
    assert sinr(1.0, 0.49, jam_dist2=4.0, c_jam=3.0) == pytest.approx(1.166181, abs=1e-6)


def test_link_threshold_with_tolerance():
    ok = link_succeeds(np.ones(4), np.array([1.0, 1.0 + 1e-10, 1.0 + 1e-6, 0.0]), None, 0.0, 1.0)
    # exactly at range: counts; 1e-10 over: within the 1e-9 tolerance; 1e-6 over: fails
    assert ok.tolist() == [True, True, False, True]
    # jammer at d_j^2 = 3: range^2 = 1 / (1 + 3/3) = 0.5
    jam = link_succeeds(1.0, np.array([0.5, 0.51]), np.array(3.0), 3.0, 1.0)
    assert jam.tolist() == [True, False]
    # directional boresight: g = 2, range sqrt(2) -> d^2 = 2 succeeds, 2.01 fails
    assert link_succeeds(2.0, np.array([2.0, 2.01]), None, 0.0, 1.0).tolist() == [True, False]
