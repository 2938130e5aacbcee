"""Geometry of the baseline planner: retrieval points and relay points (paper, "A baseline
controller"; SPEC.md, "The baseline ... with its corrections"), batched over games.

Lengths in R_com units of the config (``r_com`` is passed explicitly). Sender at (0, 0),
receiver at (R, 0).

Decisions where the paper is vague:

* Retrieval point, segment case: when the straight segment [p_k, p_r] meets the closed ball
  B(p_s, R_com), every point of the segment inside the ball is a minimiser of
  |p - p_k| + |p_r - p|. The tie is broken by the point where the segment *enters* the ball (the
  one nearest to p_k: the retriever flies least before it holds the message).
* Retrieval point, boundary case: otherwise the minimiser lies on the circle |p| = R_com, on the
  arc between the directions of p_r and p_k. It is found by a 33-point scan of that arc and a
  golden-section refinement of the best bracket (about 1e-12 R_com); a tie between scan points
  goes to the first one from the receiver's side.
* Drones that hold the message already (a game taken over mid-way) have retrieval distance 0 and
  their retrieval / relay point is their current position.
* The projection bar p_i of a drone onto L_k is onto the *segment* [hat p_k, p_r] (clamped), so a
  drone behind the receiver or behind the retrieval point gets the segment's end point.
* Hop index i: drones other than the retriever (and inside the node set) are ranked by their
  (unclamped) coordinate along L_k, ties by drone index; the first has i = 1 (SPEC fix 1).
* The lambda case uses <= (SPEC fix 2); lambda is clipped to [0, a].
"""

from __future__ import annotations

import numpy as np

_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)
_SCAN = 33
_GOLDEN_ITERS = 60


def retrieval_points(
    pos: np.ndarray, R: np.ndarray, holds: np.ndarray, r_com: float
) -> tuple[np.ndarray, np.ndarray]:
    """Retrieval point hat p_k of every drone and its distance c_k = |hat p_k - p_k|.

    Args:
        pos: (n, K, 2) drone positions.
        R: (n,) base distances.
        holds: (n, K) bool, drones that already hold the message (retrieval distance 0).
        r_com: communication range.

    Returns:
        hat (n, K, 2) and c (n, K).
    """
    n, K, _ = pos.shape
    pr = np.zeros((n, 1, 2))
    pr[:, 0, 0] = R
    dist_s = np.hypot(pos[..., 0], pos[..., 1])  # (n, K)
    inside = dist_s <= r_com
    # segment case: smallest t >= 0 with |p_k + t (p_r - p_k)| = r_com
    e = pr - pos  # (n, K, 2)
    ee = np.einsum("nkd,nkd->nk", e, e)
    pe = np.einsum("nkd,nkd->nk", pos, e)
    pp = dist_s * dist_s
    disc = pe * pe - ee * (pp - r_com * r_com)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_in = (-pe - np.sqrt(np.maximum(disc, 0.0))) / np.where(ee > 0, ee, 1.0)
    seg = (~inside) & (disc >= 0) & (t_in >= 0) & (t_in <= 1)
    seg_pt = pos + np.clip(t_in, 0.0, 1.0)[..., None] * e
    # project the entry point onto the circle (removes rounding error in its radius)
    seg_pt *= (r_com / np.maximum(np.hypot(seg_pt[..., 0], seg_pt[..., 1]), 1e-300))[..., None]
    bnd_pt = _boundary_point(pos, R, r_com)
    hat = np.where(inside[..., None], pos, np.where(seg[..., None], seg_pt, bnd_pt))
    hat = np.where(holds[..., None], pos, hat)
    c = np.hypot(*(hat - pos).transpose(2, 0, 1))
    return hat, c


def _arc_cost(theta: np.ndarray, pos: np.ndarray, R: np.ndarray, r_com: float) -> np.ndarray:
    """|p - p_k| + |p_r - p| for p = r_com (cos theta, sin theta); theta (n, K, m)."""
    x, y = r_com * np.cos(theta), r_com * np.sin(theta)
    d1 = np.hypot(x - pos[..., 0, None], y - pos[..., 1, None])
    d2 = np.hypot(x - R[:, None, None], y)
    return d1 + d2


def _boundary_point(pos: np.ndarray, R: np.ndarray, r_com: float) -> np.ndarray:
    """(n, K, 2): minimiser of |p - p_k| + |p_r - p| on the circle |p| = r_com."""
    alpha = np.arctan2(pos[..., 1], pos[..., 0])  # (n, K), receiver at angle 0
    frac = np.linspace(0.0, 1.0, _SCAN)
    theta = alpha[..., None] * frac  # (n, K, m): from the receiver's direction to the drone's
    cost = _arc_cost(theta, pos, R, r_com)
    best = np.argmin(cost, axis=-1)  # first minimum: nearest the receiver's side
    lo = alpha * (np.maximum(best - 1, 0) / (_SCAN - 1))
    hi = alpha * (np.minimum(best + 1, _SCAN - 1) / (_SCAN - 1))
    # golden-section search on [lo, hi] (works for either sign of alpha)
    a, b = lo, hi
    x1 = b - _GOLDEN * (b - a)
    x2 = a + _GOLDEN * (b - a)
    f1 = _arc_cost(x1[..., None], pos, R, r_com)[..., 0]
    f2 = _arc_cost(x2[..., None], pos, R, r_com)[..., 0]
    for _ in range(_GOLDEN_ITERS):
        left = f1 <= f2
        b = np.where(left, x2, b)
        a = np.where(left, a, x1)
        x2n = np.where(left, x1, a + _GOLDEN * (b - a))
        x1n = np.where(left, b - _GOLDEN * (b - a), x2)
        f_new = _arc_cost(np.where(left, x1n, x2n)[..., None], pos, R, r_com)[..., 0]
        f1, f2 = np.where(left, f_new, f2), np.where(left, f1, f_new)
        x1, x2 = x1n, x2n
    th = 0.5 * (a + b)
    return r_com * np.stack([np.cos(th), np.sin(th)], axis=-1)


def hop_ranks(along: np.ndarray, node: np.ndarray) -> np.ndarray:
    """Hop index i >= 1 of every node drone by its coordinate ``along`` L_k (ties by index).

    Args:
        along: (..., K) coordinate along L_k of each drone.
        node: (..., K) bool, drones that take part (the retriever excluded).

    Returns:
        (..., K) int: 1 + number of node drones ahead of it (lower coordinate, or equal
        coordinate and lower index); undefined (0) for drones outside ``node``.
    """
    K = along.shape[-1]
    idx = np.arange(K)
    before = (along[..., None, :] < along[..., :, None]) | (
        (along[..., None, :] == along[..., :, None]) & (idx[None, :] < idx[:, None])
    )  # [..., i, j]: j comes before i
    before &= node[..., None, :]
    return np.where(node, 1 + before.sum(-1), 0)


def relay_points(
    pos: np.ndarray,
    hat_k: np.ndarray,
    c_k: np.ndarray,
    pr: np.ndarray,
    node: np.ndarray,
    holds: np.ndarray,
    r_com: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate relay points hat p_i of every drone for a batch of retriever choices.

    Args:
        pos: (n, B, K, 2) drone positions (broadcast over B retriever choices).
        hat_k: (n, B, 2) retrieval point of the retriever of each choice.
        c_k: (n, B) its retrieval distance.
        pr: (n, 1, 2) receiver position.
        node: (n, B, K) bool, drones in the node set other than the retriever.
        holds: (n, 1 or B, K) bool, drones that hold the message (relay point = position).
        r_com: communication range.

    Returns:
        points (n, B, K, 2) (the drone's own position where ``node`` is False) and the hop
        index (n, B, K).
    """
    L = pr - hat_k  # (n, B, 2)
    ell = np.hypot(L[..., 0], L[..., 1])  # (n, B)
    u = L / np.maximum(ell, 1e-300)[..., None]
    rel = pos - hat_k[:, :, None, :]  # (n, B, K, 2)
    along = np.einsum("nbkd,nbd->nbk", rel, u)
    i_hop = hop_ranks(along, node)
    t = np.clip(along, 0.0, ell[..., None])
    bar = hat_k[:, :, None, :] + t[..., None] * u[:, :, None, :]
    off = pos - bar
    a = np.hypot(off[..., 0], off[..., 1])
    d = t
    c = c_k[..., None]
    iR = i_hop * r_com
    D = c + np.maximum(0.0, d - iR)
    reach = a <= D
    lam1 = a - c
    case1 = np.sqrt(d * d + lam1 * lam1) <= iR
    e = a - c + iR
    with np.errstate(divide="ignore", invalid="ignore"):
        lam2 = (e * e - d * d) / (2.0 * e)
    lam = np.clip(np.where(case1, lam1, lam2), 0.0, a)
    v = off / np.maximum(a, 1e-300)[..., None]
    q = bar + np.where(reach, 0.0, lam)[..., None] * v
    q = np.where(holds[..., None], pos, q)
    q = np.where(node[..., None], q, pos)
    return q, i_hop


def relay_condition_ok(
    point: np.ndarray,
    pos: np.ndarray,
    hat_k: np.ndarray,
    c_k: np.ndarray,
    i_hop: np.ndarray,
    r_com: float,
    tol: float = 1e-9,
) -> np.ndarray:
    """True where |q - p_i| <= c + max(0, |q - hat p_k| - i R_com) (the relay condition).

    Shapes broadcast: point, pos, hat_k (..., 2); c_k, i_hop (...).
    """
    lhs = np.hypot(*np.moveaxis(point - pos, -1, 0))
    rhs = c_k + np.maximum(0.0, np.hypot(*np.moveaxis(point - hat_k, -1, 0)) - i_hop * r_com)
    return lhs <= rhs + tol
