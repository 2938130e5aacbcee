"""The baseline planner (paper, "A baseline controller", with SPEC.md's three corrections),
vectorised over games.

For every game the planner returns a relay chain: the retriever, then the drones that carry the
message in order, each with its relay point (the retriever's is its retrieval point hat p_k).
The other drones are passive.

Steps, each batched over the n games (Python loops run only over retriever choices, hop counts
or repulsion sweeps, never over games):

1. Retrieval points hat p_k (:mod:`relay_gym.baseline.geometry`).
2. For every retriever k: relay points of the other drones, the graph G_k with nodes s, the K
   drones and r and the five edge types (SPEC fix 3: w(s, r) = max(0, |p_r - hat p_k| - R_com)),
   and its shortest s -> r path. The node s stands for the retriever at hat p_k, so a path's
   length is c_k + the sum of its edge weights (the message carrying distance D).
3. Second run without the passive drones of step 2's best chain (relay points recomputed with
   the hop indices of the smaller node set); kept if it is at least as short.
4. Repulsion for the chosen retriever (below), then a final shortest-path run over all drones.
   The final plan is the shortest of the three candidates (ties: the later candidate).

Shortest paths: a layered Bellman-Ford (min-plus) relaxation over the (K + 2)-node weight
matrices, exact for nonnegative weights. Tie rules: among paths whose length is within 1e-9 of
the shortest, the one with the fewest hops (fewer hand-overs, and each hand-over takes at least
one step), then the lowest predecessor index; among retrievers, the shortest total, then the
fewest hops, then the lowest drone index.

Repulsion (the paper gives the idea only; the project's rule): all drones other than the
retriever take part, passive ones included (so that in the dimensioning state x#, where every
drone sits at one point behind the receiver, the drones spread into a chain). Relay points are
moved along L_k only, in two sweeps that are repeated (at most ``REPULSION_ROUNDS`` times) until
no point moves:

* forward sweep, anchored at the retriever's point: in order of their coordinate along L_k, a
  point closer than R_com to the last placed point (the previous point of the sweep) is pushed
  towards the receiver until it is R_com from that point, but not past the receiver;
* backward sweep, anchored at the receiver: in reverse order, a point closer than R_com to the
  last placed point (the receiver first) is pushed back towards the retriever until it is R_com
  from it, but not behind the retrieval point.

A push is shortened to the largest length (bisection) at which the drone's relay condition
|q - p_i| <= c_k + max(0, |q - hat p_k| - i R_com) still holds: a drone without remaining
movement budget (a fixed drone, e.g. one that holds the message already) does not move.

Mid-game planning (takeover): drones that hold the message have retrieval distance 0, a relay
point at their position and an edge weight w(s, i) = 0 (they are sources of the message too).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relay_gym.baseline.geometry import (
    hop_ranks,
    relay_condition_ok,
    relay_points,
    retrieval_points,
)
from relay_gym.baseline.relay_graph import TIE_TOL, edge_weights, shortest_paths

#: Upper bound on the forward/backward sweep pairs of the repulsion step.
REPULSION_ROUNDS = 4
_BISECT = 24


@dataclass
class Plan:
    """A relay plan for n games of K drones.

    Attributes:
        chain: (n, K) int, drone indices in relay order (retriever first), -1 after the end.
        length: (n,) int, drones in the chain (>= 1).
        point: (n, K, 2) relay point of each *drone* (by drone index; the retriever's is its
            retrieval point; a passive drone's is its position).
        rank: (n, K) int, position of each drone in the chain, -1 for passive drones.
        distance: (n,) the plan's message carrying distance D (R_com).
        retrieval: (n, K, 2) retrieval point of each drone.
    """

    chain: np.ndarray
    length: np.ndarray
    point: np.ndarray
    rank: np.ndarray
    distance: np.ndarray
    retrieval: np.ndarray


def _chains_from_paths(
    retriever: np.ndarray, inner: np.ndarray, K: int
) -> tuple[np.ndarray, np.ndarray]:
    """Chain (n, K) drone indices (retriever first) from inner path nodes (n, K) of G_k."""
    n = retriever.shape[0]
    chain = np.full((n, K), -1, dtype=np.int64)
    chain[:, 0] = retriever
    drones = np.where(inner >= 1, inner - 1, -1)[:, : K - 1]
    chain[:, 1:] = drones
    length = (chain >= 0).sum(axis=1)
    return chain, length


def _best_retriever(total: np.ndarray, hops: np.ndarray, allowed: np.ndarray) -> np.ndarray:
    """(n,) index of the best retriever: shortest, then fewest hops, then lowest index."""
    total = np.where(allowed, total, np.inf)
    best = total.min(axis=1, keepdims=True)
    near = total <= best + TIE_TOL
    key = np.where(near, hops, np.iinfo(np.int64).max)
    return np.argmin(key, axis=1)


def _run(
    pos: np.ndarray,
    R: np.ndarray,
    holds: np.ndarray,
    hat: np.ndarray,
    c: np.ndarray,
    member: np.ndarray,
    r_com: float,
) -> dict[str, np.ndarray]:
    """Shortest chains with every member drone as retriever; the best one per game."""
    n, K, _ = pos.shape
    eye = np.eye(K, dtype=bool)
    node = member[:, None, :] & ~eye[None]  # (n, B=K, K)
    pr = np.zeros((n, 1, 2))
    pr[:, 0, 0] = R
    pts, _ = relay_points(
        np.broadcast_to(pos[:, None], (n, K, K, 2)), hat, c, pr, node, holds[:, None], r_com
    )
    W = edge_weights(pts, hat, node, holds[:, None], R, r_com)
    length, hops, inner = shortest_paths(W)
    total = c + length  # (n, K)
    k = _best_retriever(total, hops, member)
    g = np.arange(n)
    chain, clen = _chains_from_paths(k, inner[g, k], K)
    return {
        "retriever": k,
        "points": pts[g, k],  # (n, K, 2)
        "total": total[g, k],
        "hops": hops[g, k],
        "chain": chain,
        "length": clen,
    }


def _better(new: dict, old: dict) -> np.ndarray:
    """(n,) bool: candidate ``new`` is at least as good as ``old`` (shorter, or tie and not
    more hops)."""
    shorter = new["total"] < old["total"] - TIE_TOL
    tie = np.abs(new["total"] - old["total"]) <= TIE_TOL
    return shorter | (tie & (new["hops"] <= old["hops"]))


def _merge(take_new: np.ndarray, new: dict, old: dict) -> dict:
    out = {}
    for key in old:
        m = take_new.reshape((-1,) + (1,) * (old[key].ndim - 1))
        out[key] = np.where(m, new[key], old[key])
    return out


def repulse(
    points: np.ndarray,
    pos: np.ndarray,
    hat_k: np.ndarray,
    c_k: np.ndarray,
    R: np.ndarray,
    node: np.ndarray,
    r_com: float,
) -> np.ndarray:
    """The repulsion step (module docstring): relay points (n, K, 2) spread along L_k.

    Args:
        points: (n, K, 2) relay points for the chosen retriever; pos: (n, K, 2) positions;
        hat_k: (n, 2) retrieval point; c_k: (n,) retrieval distance; R: (n,);
        node: (n, K) bool, drones that may move (the retriever and holders excluded).
    """
    n, K, _ = points.shape
    pts = points.copy()
    pr = np.stack([R, np.zeros(n)], axis=-1)
    L = pr - hat_k
    ell = np.hypot(L[:, 0], L[:, 1])
    u = L / np.maximum(ell, 1e-300)[:, None]
    w = np.stack([-u[:, 1], u[:, 0]], axis=-1)  # lateral unit vector
    g = np.arange(n)
    for _ in range(REPULSION_ROUNDS):
        moved_any = np.zeros(n, dtype=bool)
        for direction in (1.0, -1.0):
            rel = pts - hat_k[:, None, :]
            s = np.einsum("nkd,nd->nk", rel, u)
            h = np.einsum("nkd,nd->nk", rel, w)
            i_hop = hop_ranks(s, node)
            key = np.where(node, direction * s, np.inf)
            order = np.argsort(key, axis=1, kind="stable")
            # anchor: the retriever's point (forward) or the receiver (backward)
            a_s = np.zeros(n) if direction > 0 else ell.copy()
            a_h = np.zeros(n)
            for r in range(K):
                j = order[:, r]
                valid = node[g, j]
                sj, hj = s[g, j], h[g, j]
                dh = hj - a_h
                gap = np.sqrt(np.maximum(0.0, r_com * r_com - dh * dh))
                dist = np.hypot(sj - a_s, dh)
                if direction > 0:
                    goal = np.minimum(a_s + gap, ell)
                    need = valid & (dist < r_com - TIE_TOL) & (goal > sj + TIE_TOL)
                else:
                    goal = np.maximum(a_s - gap, 0.0)
                    need = valid & ((dist < r_com - TIE_TOL) | (sj > a_s)) & (goal < sj - TIE_TOL)
                push = np.where(need, goal - sj, 0.0)
                new_s = _feasible_push(
                    sj, push, hj, hat_k, u, w, pos[g, j], c_k, i_hop[g, j], r_com
                )
                moved = need & (np.abs(new_s - sj) > TIE_TOL)
                moved_any |= moved
                new_pt = hat_k + new_s[:, None] * u + hj[:, None] * w
                pts[g, j] = np.where(moved[:, None], new_pt, pts[g, j])
                s[g, j] = np.where(moved, new_s, sj)
                a_s = np.where(valid, s[g, j], a_s)
                a_h = np.where(valid, hj, a_h)
        if not moved_any.any():
            break
    return pts


def _feasible_push(
    s0: np.ndarray,
    push: np.ndarray,
    h: np.ndarray,
    hat_k: np.ndarray,
    u: np.ndarray,
    w: np.ndarray,
    p: np.ndarray,
    c_k: np.ndarray,
    i_hop: np.ndarray,
    r_com: float,
) -> np.ndarray:
    """New coordinate s0 + f push, f in [0, 1] the largest (bisection) keeping the relay
    condition; all arrays (n,) or (n, 2)."""

    def ok(f: np.ndarray) -> np.ndarray:
        q = hat_k + (s0 + f * push)[:, None] * u + h[:, None] * w
        return relay_condition_ok(q, p, hat_k, c_k, i_hop, r_com)

    full = ok(np.ones_like(s0))
    lo, hi = np.zeros_like(s0), np.ones_like(s0)
    todo = ~full & (push != 0)
    if todo.any():
        for _ in range(_BISECT):
            mid = 0.5 * (lo + hi)
            good = ok(mid)
            lo = np.where(good, mid, lo)
            hi = np.where(good, hi, mid)
    f = np.where(full, 1.0, lo)
    return s0 + f * push


def plan_games(
    pos: np.ndarray,
    R: np.ndarray,
    holds: np.ndarray,
    r_com: float,
    hop_range: float | None = None,
) -> Plan:
    """Relay plans for n games from their current state.

    Args:
        pos: (n, K, 2) drone positions; R: (n,) base distances;
        holds: (n, K) bool, drones that already hold the message.
        r_com: communication range (the sender's range: retrieval points).
        hop_range: the range assumed for drone-to-drone and drone-to-receiver hops (relay
            condition, edge weights, repulsion spacing); None: ``r_com`` (the paper's planner).
            A directional drone aimed at its receiver reaches sqrt(2) R_com, so a planner for
            directional scenarios may assume more than R_com.
    """
    r_send = r_com
    r_com = r_com if hop_range is None else float(hop_range)
    pos = np.asarray(pos, dtype=np.float64)
    R = np.asarray(R, dtype=np.float64)
    holds = np.asarray(holds, dtype=bool)
    n, K, _ = pos.shape
    g = np.arange(n)
    hat, c = retrieval_points(pos, R, holds, r_send)
    everyone = np.ones((n, K), dtype=bool)
    best = _run(pos, R, holds, hat, c, everyone, r_com)
    # second run without the passive drones
    member = np.zeros((n, K), dtype=bool)
    for r in range(K):
        j = best["chain"][:, r]
        member[g[j >= 0], j[j >= 0]] = True
    second = _run(pos, R, holds, hat, c, member, r_com)
    best = _merge(_better(second, best), second, best)
    # repulsion for the chosen retriever, then the final run
    k = best["retriever"]
    eye = np.eye(K, dtype=bool)
    node = ~eye[k]  # (n, K)
    pr = np.zeros((n, 1, 2))
    pr[:, 0, 0] = R
    pts1, _ = relay_points(
        pos[:, None], hat[g, k][:, None], c[g, k][:, None], pr, node[:, None], holds[:, None], r_com
    )
    pts1 = pts1[:, 0]
    movable = node & ~holds
    pts_rep = repulse(pts1, pos, hat[g, k], c[g, k], R, movable, r_com)
    W = edge_weights(pts_rep[:, None], hat[g, k][:, None], node[:, None], holds[:, None], R, r_com)
    length, hops, inner = shortest_paths(W[:, 0])
    chain, clen = _chains_from_paths(k, inner, K)
    final = {
        "retriever": k,
        "points": pts_rep,
        "total": c[g, k] + length,
        "hops": hops,
        "chain": chain,
        "length": clen,
    }
    best = _merge(_better(final, best), final, best)
    # assemble
    chain, clen = best["chain"], best["length"]
    rank = np.full((n, K), -1, dtype=np.int64)
    for r in range(K):
        j = chain[:, r]
        on = j >= 0
        rank[g[on], j[on]] = r
    point = np.where((rank >= 0)[..., None], best["points"], pos)
    kk = best["retriever"]
    point[g, kk] = hat[g, kk]
    return Plan(chain, clen, point, rank, best["total"], hat)
