"""Shortest paths, retriever choice and repulsion on small hand-built games."""

import numpy as np
import pytest

from relay_gym.baseline.planner import plan_games, shortest_paths

INF = np.inf


def test_shortest_path_prefers_fewer_hops_on_a_tie():
    # nodes s=0, a=1, b=2, r=3: s->a->r = 0.4 + 0.6 = 1.0 and s->r = 1.0: tie -> the direct edge
    W = np.full((4, 4), INF)
    W[0, 1], W[1, 3], W[0, 3], W[0, 2], W[2, 3] = 0.4, 0.6, 1.0, 0.7, 0.7
    length, hops, inner = shortest_paths(W[None])
    assert length[0] == pytest.approx(1.0) and hops[0] == 1 and inner[0].tolist() == [-1, -1]


def test_shortest_path_through_two_relays():
    # s->a 0.2, a->b 0.1, b->r 0.3 (total 0.6) beats s->b->r = 0.5 + 0.3 and s->r = 2
    W = np.full((4, 4), INF)
    W[0, 1], W[1, 2], W[2, 3], W[0, 2], W[0, 3], W[1, 3] = 0.2, 0.1, 0.3, 0.5, 2.0, 1.0
    length, hops, inner = shortest_paths(W[None])
    assert length[0] == pytest.approx(0.6) and hops[0] == 3 and inner[0].tolist() == [1, 2]


def test_plan_two_drones_hand_computed():
    # R = 4. Drone 0 at (0.5, 0) is in the sender's range (c = 0); drone 1 at (2, 0) is on
    # L_0, so its relay point is (2, 0). G_0: s->1 = 1.5 - 1 = 0.5, 1->r = 2 - 1 = 1,
    # s->r = 3.5 - 1 = 2.5: D = 1.5 via drone 1.
    # Retriever 1: hat = (1, 0), c = 1; drone 0 projects behind hat (clamped to (1, 0), a = 0.5
    # <= D = 1), s->0 = 0, 0->r = 2, s->r = 2: total 3 > 1.5.
    pos = np.array([[[0.5, 0.0], [2.0, 0.0]]])
    p = plan_games(pos, np.array([4.0]), np.zeros((1, 2), bool), 1.0)
    assert p.chain[0].tolist() == [0, 1]
    assert p.distance[0] == pytest.approx(1.5)
    assert np.allclose(p.point[0], [[0.5, 0.0], [2.0, 0.0]])


def test_passive_drone_far_away():
    # A third drone far off the line at (2, 5) cannot help; it stays passive (rank -1) and its
    # "point" is its own position.
    pos = np.array([[[0.5, 0.0], [2.0, 0.0], [2.0, 5.0]]])
    p = plan_games(pos, np.array([4.0]), np.zeros((1, 3), bool), 1.0)
    assert p.chain[0].tolist() == [0, 1, -1] and p.rank[0, 2] == -1
    assert np.allclose(p.point[0, 2], (2.0, 5.0))


def test_repulsion_spreads_the_dimensioning_cluster():
    # x# for K = 3, R = 5: all drones at (5.5, 0). Every retrieval point is (1, 0), c = 4.5.
    # Retriever 0: the others project onto L_0's end, the receiver (5, 0): without repulsion
    # s->i = 4 - 1 = 3 = s->r, so the direct path (D = 4.5 + 3 = 7.5) would win.
    # Backward sweep from the receiver: drone 1 -> (4, 0) (R_com from r), drone 2 -> (3, 0);
    # relay condition holds (|q - p| = 5.5 - x <= 4.5 + max(0, x - 1 - i)). Then
    # s->2 = 2 - 1 = 1, 2->1 = 0, 1->r = 0: D = 4.5 + 1 = 5.5, chain 0, 2, 1.
    pos = np.full((1, 3, 2), 0.0)
    pos[..., 0] = 5.5
    p = plan_games(pos, np.array([5.0]), np.zeros((1, 3), bool), 1.0)
    assert p.chain[0].tolist() == [0, 2, 1]
    assert p.distance[0] == pytest.approx(5.5)
    assert np.allclose(p.point[0], [[1.0, 0.0], [4.0, 0.0], [3.0, 0.0]])


def test_mid_game_holder_is_a_retriever_at_distance_zero():
    # Drone 0 holds the message at (2, 0), R = 4: c = 0, s->r = 2 - 1 = 1. Drone 1 at (2, 3):
    # bar = (2, 0), a = 3 > D = 0; case 1 fails (3 > 1), e = 3 + 1 = 4, lambda = 16 / 8 = 2,
    # point (2, 2); s->1 = 1, 1->r = sqrt(8) - 1 = 1.83: the direct path (D = 1) wins.
    pos = np.array([[[2.0, 0.0], [2.0, 3.0]]])
    holds = np.array([[True, False]])
    p = plan_games(pos, np.array([4.0]), holds, 1.0)
    assert p.chain[0].tolist() == [0, -1]
    assert p.distance[0] == pytest.approx(1.0)
    assert np.allclose(p.retrieval[0, 0], (2.0, 0.0))


def test_plans_are_batched_consistently():
    # the same game planned alone and inside a batch gives the same plan
    rng = np.random.default_rng(3)
    pos = rng.uniform(-1, 5, size=(6, 4, 2))
    R = rng.uniform(4, 8, size=6)
    holds = np.zeros((6, 4), bool)
    batch = plan_games(pos, R, holds, 1.0)
    for i in range(6):
        one = plan_games(pos[i : i + 1], R[i : i + 1], holds[i : i + 1], 1.0)
        assert one.chain[0].tolist() == batch.chain[i].tolist()
        assert np.allclose(one.point[0], batch.point[i])
