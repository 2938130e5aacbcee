"""The communication model (SPEC.md, "Communication"), vectorised over any leading shape.

For a transmitter at p_t with orientation phi_t and an (isotropic) receiver at p_r:
theta = wrap(atan2(p_r - p_t) - phi_t) in [-pi, pi); gain g = 1 for isotropic transmitters,
g(theta) = |sum_{l<L} exp(j 2 pi l sin(theta) / L)| for |theta| <= pi/2 (else 0) for directional
ones; SINR = g / (d^2 (1 + C_jam / d_j^2)) with d = |p_r - p_t| and d_j = |p_r - p_j|.
A link succeeds when SINR >= SINR_0 (1 - 1e-9).
"""

from __future__ import annotations

import numpy as np

#: Relative tolerance of the link test, so a hand-over at exactly the range edge counts.
LINK_TOLERANCE = 1e-9


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angle wrapped into [-pi, pi)."""
    return np.mod(np.asarray(angle) + np.pi, 2 * np.pi) - np.pi


def array_gain(theta: np.ndarray, n_elements: int) -> np.ndarray:
    """Gain of an L-element array at angle theta off boresight (0 behind the array).

    For L = 2 this is 2 |cos(pi sin(theta) / 2)|: 2 on boresight, 0 at |theta| = pi/2.
    """
    theta = np.asarray(theta, dtype=np.float64)
    s = np.sin(theta)
    if n_elements == 1:
        g = np.ones_like(s)
    elif n_elements == 2:
        g = 2.0 * np.abs(np.cos(0.5 * np.pi * s))
    else:
        phase = (2.0 * np.pi / n_elements) * s[..., None] * np.arange(n_elements)
        g = np.hypot(np.cos(phase).sum(-1), np.sin(phase).sum(-1))
    return np.where(np.abs(theta) <= 0.5 * np.pi, g, 0.0)


def directional_gain(
    tx_pos: np.ndarray, tx_phi: np.ndarray, rx_pos: np.ndarray, n_elements: int
) -> np.ndarray:
    """Gain of directional transmitters at tx_pos (..., 2) facing tx_phi (...) towards rx_pos."""
    delta = rx_pos - tx_pos
    theta = wrap_angle(np.arctan2(delta[..., 1], delta[..., 0]) - tx_phi)
    return array_gain(theta, n_elements)


def sinr(
    gain: np.ndarray,
    dist2: np.ndarray,
    jam_dist2: np.ndarray | None = None,
    c_jam: float = 0.0,
) -> np.ndarray:
    """SINR = g / (d^2 (1 + C_jam / d_j^2)) from the gain, squared link distance and squared
    receiver-to-jammer distance (division by zero gives inf or 0 as the limits imply)."""
    gain = np.asarray(gain, dtype=np.float64)
    dist2 = np.asarray(dist2, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = dist2
        if jam_dist2 is not None and c_jam > 0.0:
            denom = dist2 * (1.0 + c_jam / np.asarray(jam_dist2, dtype=np.float64))
        return np.where(denom > 0, gain / np.where(denom > 0, denom, 1.0), np.inf)


def link_succeeds(
    gain: np.ndarray,
    dist2: np.ndarray,
    jam_dist2: np.ndarray | None,
    c_jam: float,
    sinr_threshold: float,
) -> np.ndarray:
    """True where SINR >= SINR_0 (1 - 1e-9).

    Written without division: g d_j^2 >= SINR_0 (1 - 1e-9) d^2 (d_j^2 + C_jam), so a receiver on
    top of its transmitter always hears it and one on top of the jammer never does.
    """
    thr = sinr_threshold * (1.0 - LINK_TOLERANCE)
    if jam_dist2 is None or c_jam == 0.0:
        return gain >= thr * dist2
    return gain * jam_dist2 >= thr * dist2 * (jam_dist2 + c_jam)
