"""The graphs G_k of the baseline planner (paper, "A baseline controller") and their shortest
paths: nodes s (the retriever at its retrieval point), the drones 0..K-1 at their relay points
and r (the receiver at (R, 0)); an edge's weight is the flight it costs beyond R_com
(:func:`edge_weights`). Used by :mod:`relay_gym.baseline.planner`."""

from __future__ import annotations

import numpy as np

#: Two path lengths closer than this (in R_com) are a tie.
TIE_TOL = 1e-9


def edge_weights(
    points: np.ndarray,
    hat_k: np.ndarray,
    node: np.ndarray,
    holds: np.ndarray,
    R: np.ndarray,
    r_com: float,
) -> np.ndarray:
    """Weight matrices of the graphs G_k, nodes ordered s, drones 0..K-1, r.

    Args:
        points: (n, B, K, 2) relay points; hat_k: (n, B, 2) the retriever's retrieval point;
        node: (n, B, K) bool drones in the node set (retriever excluded);
        holds: (n, 1 or B, K) bool drones already holding the message; R: (n,).

    Returns:
        (n, B, K + 2, K + 2) weights, inf where there is no edge.
    """
    n, B, K, _ = points.shape
    M = K + 2
    W = np.full((n, B, M, M), np.inf)
    pr = np.zeros((n, 1, 2))
    pr[:, 0, 0] = R
    # (s, i): from the retriever at hat p_k to drone i's relay point (0 for holders)
    d_si = np.hypot(*np.moveaxis(points - hat_k[:, :, None, :], -1, 0))
    w_si = np.where(holds, 0.0, np.maximum(0.0, d_si - r_com))
    W[:, :, 0, 1 : K + 1] = np.where(node, w_si, np.inf)
    # (s, r)
    W[:, :, 0, K + 1] = np.maximum(0.0, np.hypot(*np.moveaxis(pr - hat_k, -1, 0)) - r_com)
    # (i, l)
    diff = points[:, :, None, :, :] - points[:, :, :, None, :]  # [.., i, l]: p_l - p_i
    w_il = np.maximum(0.0, np.hypot(diff[..., 0], diff[..., 1]) - r_com)
    pair = node[..., :, None] & node[..., None, :] & ~np.eye(K, dtype=bool)
    W[:, :, 1 : K + 1, 1 : K + 1] = np.where(pair, w_il, np.inf)
    # (i, r)
    d_ir = np.hypot(*np.moveaxis(pr[:, :, None, :] - points, -1, 0))
    W[:, :, 1 : K + 1, K + 1] = np.where(node, np.maximum(0.0, d_ir - r_com), np.inf)
    return W


def shortest_paths(W: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shortest node-0 -> node-(M-1) paths of a batch of graphs, fewest hops among ties.

    Args:
        W: (..., M, M) nonnegative weights, inf where there is no edge.

    Returns:
        length (...,), hops (...,) (edges on the path) and the path's inner nodes
        (..., M - 2) in order, -1 padded (node numbers of W).
    """
    M = W.shape[-1]
    dist = W[..., 0, :].copy()  # exactly one edge
    dist[..., 0] = np.inf
    layers = [dist[..., M - 1].copy()]
    preds = [None]
    for _ in range(2, M):
        cand = dist[..., :, None] + W  # (..., j, l)
        pred = np.argmin(cand, axis=-2)
        dist = np.take_along_axis(cand, pred[..., None, :], axis=-2)[..., 0, :]
        dist[..., 0] = np.inf
        layers.append(dist[..., M - 1].copy())
        preds.append(pred)
    by_hops = np.stack(layers, axis=-1)  # (..., M - 1): best length with h + 1 edges
    best = by_hops.min(axis=-1)
    hops = 1 + np.argmax(by_hops <= best[..., None] + TIE_TOL, axis=-1)
    # backtrack: v_H = r, v_{h-1} = pred_h[v_h]; inner nodes v_1 .. v_{H-1}
    inner = np.full(W.shape[:-2] + (M - 2,), -1, dtype=np.int64)
    node = np.full(W.shape[:-2], M - 1, dtype=np.int64)
    for h in range(M - 1, 1, -1):
        on = hops >= h
        prev = np.take_along_axis(preds[h - 1], node[..., None], axis=-1)[..., 0]
        node = np.where(on, prev, node)
        inner[..., h - 2] = np.where(on, node, -1)
    return best, hops, inner
