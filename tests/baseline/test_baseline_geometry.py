"""Retrieval points and relay points against hand-computed geometry (SPEC.md, "The baseline")."""

import math

import numpy as np
import pytest

from relay_gym.baseline.geometry import hop_ranks, relay_points, retrieval_points


def _retrieval(p, R):
    pos = np.array([[p]], dtype=float)
    hat, c = retrieval_points(pos, np.array([R]), np.zeros((1, 1), bool), 1.0)
    return hat[0, 0], c[0, 0]


def test_inside_sender_range_retrieves_where_it_is():
    hat, c = _retrieval((0.3, -0.6), 4.0)  # |p| = 0.67 <= 1
    assert np.allclose(hat, (0.3, -0.6)) and c == 0.0


def test_segment_case_takes_the_entry_point():
    # p(t) = (-2 + 6t, 0.5 - 0.5t), |p(t)|^2 = 1  <=>  36.25 t^2 - 24.5 t + 3.25 = 0,
    # smallest root t = (24.5 - sqrt(129)) / 72.5 = 0.181272...
    t = (24.5 - math.sqrt(129.0)) / 72.5
    hat, c = _retrieval((-2.0, 0.5), 4.0)
    assert np.allclose(hat, (-2 + 6 * t, 0.5 - 0.5 * t), atol=1e-9)
    assert c == pytest.approx(t * math.hypot(6.0, 0.5), abs=1e-9)


def test_boundary_case_symmetric_foci():
    # p_k = (0, 4), p_r = (4, 0) are mirror images in the line y = x, and the segment between
    # them stays 4 / sqrt(2) > 1 from the sender, so the minimiser is on the circle at 45 deg.
    hat, c = _retrieval((0.0, 4.0), 4.0)
    s = 1 / math.sqrt(2)
    assert np.allclose(hat, (s, s), atol=1e-7)
    assert c == pytest.approx(math.hypot(s, 4 - s), abs=1e-7)


def test_boundary_case_behind_the_receiver():
    # x#-like: drone at (5.5, 0), receiver at (5, 0): the segment misses the ball, the point of
    # the circle nearest both is (1, 0), c = 4.5.
    hat, c = _retrieval((5.5, 0.0), 5.0)
    assert np.allclose(hat, (1.0, 0.0), atol=1e-9) and c == pytest.approx(4.5)


def test_holder_keeps_its_position():
    pos = np.array([[[3.0, 2.0]]])
    hat, c = retrieval_points(pos, np.array([5.0]), np.ones((1, 1), bool), 1.0)
    assert np.allclose(hat[0, 0], (3.0, 2.0)) and c[0, 0] == 0.0


def _relay(p, hat_k=(1.0, 0.0), c_k=0.5, R=5.0, extra=()):
    pts = [p, *extra]
    pos = np.array([[pts]], dtype=float)  # (1, 1, K, 2)
    K = len(pts)
    pr = np.array([[[R, 0.0]]])
    node = np.ones((1, 1, K), bool)
    q, i = relay_points(
        pos, np.array([[hat_k]]), np.array([[c_k]]), pr, node, np.zeros((1, 1, K), bool), 1.0
    )
    return q[0, 0], i[0, 0]


def test_relay_point_reachable_projection():
    # hat = (1, 0), c = 0.5, drone at (3, 0.3): bar = (3, 0), a = 0.3, d = 2, i = 1:
    # D = 0.5 + max(0, 2 - 1) = 1.5 >= a, so hat p_i = bar p_i.
    q, i = _relay((3.0, 0.3))
    assert i[0] == 1 and np.allclose(q[0], (3.0, 0.0))


def test_relay_point_second_lambda_formula():
    # drone (3, 2): a = 2, d = 2, c = 0.5, i = 1; D = 1.5 < a.  Case 1 would be lambda = 1.5
    # but sqrt(4 + 2.25) = 2.5 > 1, so lambda = (e^2 - d^2) / (2e), e = a - c + 1 = 2.5:
    # lambda = (6.25 - 4) / 5 = 0.45, q = (3, 0.45).
    # Check: |q - p| = 1.55 = 0.5 + sqrt(4 + 0.2025) - 1.
    q, _ = _relay((3.0, 2.0))
    assert np.allclose(q[0], (3.0, 0.45))


def test_relay_point_first_lambda_formula_uses_le():
    # drone (1.5, 1): bar = (1.5, 0), a = 1, d = 0.5, D = 0.5 < a; lambda = a - c = 0.5 and
    # sqrt(0.25 + 0.25) = 0.707 <= 1 R_com, so q = (1.5, 0.5).
    q, _ = _relay((1.5, 1.0))
    assert np.allclose(q[0], (1.5, 0.5))
    # exactly on the case boundary: d = 0.6, a - c = 0.8 -> sqrt(0.36 + 0.64) = 1 = i R_com,
    # "<=" keeps case 1: lambda = 0.8 (case 2 would give e = 1.8, (3.24 - 0.36) / 3.6 = 0.8
    # too: the two formulas agree at the boundary, so the point is (1.6, 0.8) either way).
    q, _ = _relay((1.6, 1.3))
    assert np.allclose(q[0], (1.6, 0.8))


def test_hop_index_counts_from_one_after_the_retriever():
    # second drone (2.5, 3) lies ahead of the first (3, 2)?  No: along L_k the coordinates are
    # 2 (x = 3) and 1.5 (x = 2.5), so the drone at x = 2.5 is hop 1 and the other hop 2.
    # Drone (3, 2) with i = 2: D = 0.5 + max(0, 2 - 2) = 0.5 < a = 2; case 1 lambda = 1.5,
    # sqrt(4 + 2.25) = 2.5 > 2, so e = 2 - 0.5 + 2 = 3.5, lambda = (12.25 - 4) / 7 = 1.178571.
    q, i = _relay((3.0, 2.0), extra=[(2.5, 3.0)])
    assert list(i) == [2, 1]
    assert np.allclose(q[0], (3.0, 8.25 / 7))


def test_hop_ranks_ties_by_index():
    along = np.array([[2.0, 1.0, 2.0, 0.5]])
    node = np.array([[True, True, True, False]])
    assert hop_ranks(along, node).tolist() == [[2, 1, 3, 0]]
