"""Actions as the environments expose them (SPEC.md, "Actions as the environments expose them").

Continuous, per drone a in [-1, 1]^2 (isotropic) or [-1, 1]^3 (directional):
dp = sigma_p a[0:2] (then clipped onto the ball by the engine), dphi = sigma_phi a[2].
Discrete, per drone an integer 3 m + n (directional, 27 actions) or m (isotropic, 9 actions):
motion m = 0 stays, m >= 1 moves sigma_p at angle 2 pi (m - 1) / 8; antenna n in {0, 1, 2} turns
by -sigma_phi, 0, +sigma_phi.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from relay_gym.core.config import ACTION_TYPES, RelayConfig


def check_action_type(action_type: object) -> str:
    """The action type if it is "continuous" or "discrete"; else a ValueError."""
    if action_type not in ACTION_TYPES:
        raise ValueError(
            f"action_type: got {action_type!r}; allowed: {' or '.join(map(repr, ACTION_TYPES))}"
        )
    return str(action_type)


def n_discrete_actions(config: RelayConfig) -> int:
    """Discrete actions per drone: 27 when directional, else 9."""
    return 27 if config.directional else 9


def drone_action_space(config: RelayConfig, action_type: str) -> spaces.Space:
    """Action space of one drone: Box(-1, 1, (2 or 3,)) or Discrete(9 or 27)."""
    if check_action_type(action_type) == "continuous":
        return spaces.Box(-1.0, 1.0, (config.action_dim,), dtype=np.float32)
    return spaces.Discrete(n_discrete_actions(config))


def joint_action_space(config: RelayConfig, action_type: str) -> spaces.Space:
    """Joint action space of K drones: Box(-1, 1, (K, 2 or 3)) or MultiDiscrete([9 or 27] * K)."""
    K = config.n_agents
    if check_action_type(action_type) == "continuous":
        return spaces.Box(-1.0, 1.0, (K, config.action_dim), dtype=np.float32)
    return spaces.MultiDiscrete(np.full(K, n_discrete_actions(config), dtype=np.int64))


def blank_actions(config: RelayConfig, action_type: str, n: int) -> np.ndarray:
    """Zero joint actions for ``n`` games: (n, K, action_dim) floats (continuous) or (n, K) int64
    indices (discrete). A policy's batch starts from these and fills in its active games; the
    engine ignores the actions of games that have ended."""
    if check_action_type(action_type) == "continuous":
        return np.zeros((n, config.n_agents, config.action_dim))
    return np.zeros((n, config.n_agents), dtype=np.int64)


def _motion_table(sigma_p: float) -> np.ndarray:
    """(9, 2): displacement of each discrete motion index."""
    ang = 2 * np.pi * np.arange(8) / 8
    moves = np.zeros((9, 2))
    moves[1:, 0] = sigma_p * np.cos(ang)
    moves[1:, 1] = sigma_p * np.sin(ang)
    return moves


def _scaled_motion(sigma_p: float, a: np.ndarray) -> np.ndarray:
    """dp = sigma_p * a (..., 2); where that product overflows (a finite but huge), dp is the
    length-sigma_p vector in a's direction, which is what the engine's clip onto the ball of
    radius sigma_p makes of it."""
    with np.errstate(over="ignore"):
        dp = sigma_p * a
    over = ~np.isfinite(dp).all(axis=-1)
    if over.any():
        unit = a[over] / np.abs(a[over]).max(axis=-1, keepdims=True)
        dp[over] = unit * (sigma_p / np.sqrt((unit * unit).sum(axis=-1)))[:, None]
    return dp


class ActionDecoder:
    """Turns a batch of env actions into the engine's (dp, dphi), checking them first.

    ``decode(actions)`` takes continuous actions shaped (n, K, 2 or 3) or discrete ones shaped
    (n, K) and returns dp (n, K, 2) in R_com and dphi (n, K) in radians (None if isotropic).
    A wrong shape, a non-numeric or non-integer dtype, NaN/inf or an out-of-range index raises
    ``ValueError`` naming the problem, and nothing is changed.
    """

    def __init__(self, config: RelayConfig, action_type: str, name: str = "action") -> None:
        self.config = config
        self.action_type = check_action_type(action_type)
        self.name = name
        self._moves = _motion_table(config.sigma_p)
        self._turns = np.array([-config.sigma_phi, 0.0, config.sigma_phi])
        self.n_choices = n_discrete_actions(config)

    def decode(self, actions: object, n: int | None) -> tuple[np.ndarray, np.ndarray | None]:
        """(dp, dphi) for a batch of ``n`` joint actions, or for one unbatched joint action
        (shape (K, ...)) when ``n`` is None; the results always carry the batch axis."""
        K = self.config.n_agents
        arr = np.asarray(actions)
        batch = () if n is None else (n,)
        if self.action_type == "continuous":
            shape = batch + (K, self.config.action_dim)
            if arr.shape != shape:
                raise ValueError(f"{self.name}: got shape {arr.shape}; expected {shape}")
            if n is None:
                arr = arr[None]
            if arr.dtype.kind not in "fiu":
                raise ValueError(f"{self.name}: got dtype {arr.dtype}; expected a float array")
            arr = arr.astype(np.float64, copy=False)
            if not np.isfinite(arr).all():
                raise ValueError(f"{self.name}: contains NaN or infinite values; must be finite")
            dp = _scaled_motion(self.config.sigma_p, arr[..., :2])
            # |a[2]| > 1 turns by sigma_phi, as the engine's clip would: clipping a first is the
            # same number and cannot overflow
            turn = np.clip(arr[..., 2], -1.0, 1.0) if self.config.directional else None
            dphi = self.config.sigma_phi * turn if turn is not None else None
            return dp, dphi
        shape = batch + (K,)
        if arr.shape != shape:
            raise ValueError(f"{self.name}: got shape {arr.shape}; expected {shape}")
        if n is None:
            arr = arr[None]
        if arr.dtype.kind == "f":
            if not np.isfinite(arr).all() or not np.all(arr == np.round(arr)):
                raise ValueError(f"{self.name}: got non-integer values; expected integers")
            arr = arr.astype(np.int64)
        elif arr.dtype.kind not in "iu":
            raise ValueError(f"{self.name}: got dtype {arr.dtype}; expected integers")
        if arr.size and (arr.min() < 0 or arr.max() >= self.n_choices):
            raise ValueError(
                f"{self.name}: got indices in [{arr.min()}, {arr.max()}]; "
                f"allowed: 0..{self.n_choices - 1}"
            )
        if self.config.directional:
            motion, turn = np.divmod(arr, 3)
            return self._moves[motion], self._turns[turn]
        return self._moves[arr], None
