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


def scattered_engine(cfg, n: int, seed: int):  # noqa: ANN001, ANN201 - RelayConfig -> RelayEngine
    """An engine of ``n`` games of ``cfg`` reset to seeded states scattered wider than the start
    disc (drones anywhere in [-1, K + 4]^2, a jammer anywhere), each drone holding the message
    with probability 1/2: inputs for layout and permutation tests, not training states."""
    from relay_gym.core.engine import RelayEngine
    from relay_gym.core.initial_states import InitialStates

    rng = np.random.default_rng(seed)
    K = cfg.n_agents
    engine = RelayEngine(cfg, n)
    engine.reset(
        InitialStates(
            R=rng.uniform(K, K + 4, n),
            agent_pos=rng.uniform(-1, K + 4, (n, K, 2)),
            agent_phi=rng.uniform(0, 2 * np.pi, (n, K)),
            jammer_pos=rng.uniform(0, K, (n, 2)),
            jammer_vel=rng.uniform(-0.1, 0.1, (n, 2)),
        )
    )
    engine.holds[:] = rng.uniform(size=(n, K)) < 0.5
    return engine


def replayed_set_v(model, ks: tuple[int, ...], n_states: int, seed: int) -> float:  # noqa: ANN001
    """Mean over ``ks`` of a set model's mean V replayed on ``n_states`` held-out states of
    ``seed`` per K (iso): what a set run's ``best_eval_V`` records for that model."""
    from relay_gym.core.config import RelayConfig
    from relay_gym.models.set_model import load_set_policy
    from relay_gym.training.heldout import HeldoutEvaluation

    values = []
    for K in ks:
        ev = HeldoutEvaluation(RelayConfig(n_agents=K), n_states, seed)
        values.append(ev.evaluate(load_set_policy(model, ev.config))["V_mean"])
    return sum(values) / len(values)
