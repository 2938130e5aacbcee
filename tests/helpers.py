"""Small helpers shared by the tests (no game logic)."""

from __future__ import annotations

import numpy as np

GAMMA = 0.99


def table_budget_by_hand(R: float, a: float, b: float, c: float) -> float:
    """a R^2 + b R + c, the quadratic of SPEC.md's table."""
    return a * R * R + b * R + c


def discounted_sum(values: list[float], gamma: float = GAMMA) -> float:
    """sum_t gamma^t values[t]."""
    return float(sum(gamma**t * v for t, v in enumerate(values)))


def play(env, actions) -> tuple[list[float], list[np.ndarray], dict]:
    """Step ``env`` with the given actions until the episode ends; rewards, holders, last info."""
    rewards, holders, info = [], [], {}
    for action in actions:
        _, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        holders.append(info["holders"].copy())
        if terminated or truncated:
            break
    return rewards, holders, info
