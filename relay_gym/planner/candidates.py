"""The planner's candidate controllers: variants of the baseline executor (SPEC.md units).

Every candidate is the paper's planner + executor (:mod:`relay_gym.baseline`) run with one set
of :class:`~relay_gym.baseline.executor.ExecutorParams`; the planner scores all of them on the
game's current state and plays the best (:mod:`relay_gym.planner.policy`). The first candidate is
always the baseline itself, so the planner can only gain.

The set, per scenario (``sigma_p`` the largest step, ``v*`` the speed below):

* ``baseline``: the paper's rules (full speed, drones wait at their relay points, deferred
  antenna turns, hop range R_com).
* ``jit``: waiting chain drones fly *just in time* (they arrive when the message can first reach
  them, not at sigma_p and then wait): a drone that covers a distance L in N steps pays
  c_pos L^2 / N, so the slowest flight that is still on time is the cheapest. Directional
  scenarios also *spread* every antenna turn evenly over the steps left (c_phi delta^2 / N
  instead of c_phi sigma_phi |delta|).
* ``jit`` at a lower critical-path speed: 0.7 sigma_p, and 0.8 v* with
  v* = sqrt((1 - gamma) budget / c_pos) (the speed where the marginal motion cost c_pos v of a
  unit of path equals its marginal loss of discounted budget (1 - gamma) budget / v), clipped to
  [``MIN_SPEED``, sigma_p]. Only played where v* < ``SLOW_WHEN`` sigma_p (small budgets: K <= 3
  in the paper's games); elsewhere they are never better and are skipped.
* Hop ranges: the plan's relay points and the carrier's "within range" distance assume
  1.2 R_com and 1.35 R_com as well in directional scenarios (an aimed L = 2 array reaches
  sqrt(2) R_com), and 0.8 R_com as well in the isotropic jammed game (the jammer shrinks the
  range; with directional antennas the longer hops did better there).

Every candidate keeps the baseline's closed-loop fall-backs (a carrier that is within range
without a hand-over flies on to the next drone's actual position; re-planning at the deadline),
so most deliver on their own; the scoring decides, never an estimate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relay_gym.baseline.executor import ExecutorParams
from relay_gym.core.config import RelayConfig

#: Slower candidates are played only where v* < SLOW_WHEN * sigma_p.
SLOW_WHEN = 1.25
#: Lower clip of the v*-based speed, as a share of sigma_p.
MIN_SPEED = 0.5
#: Hop ranges tried, in R_com, besides R_com itself.
DIRECTIONAL_HOPS = (1.2, 1.35)
JAMMER_HOPS = (0.8,)


@dataclass(frozen=True)
class Candidate:
    """One candidate controller.

    Attributes:
        name: a short label (``baseline``, ``jit``, ``jit/v0.7``, ``jit/v*0.8/h1.2``, ...).
        params: the executor's rules; ``params.speed`` is the critical-path speed in R_com per
            step (None: sigma_p) unless ``vstar_factor`` is set.
        vstar_factor: speed = clip(vstar_factor * v*, MIN_SPEED sigma_p, sigma_p) per game.
        slow: played only where v* < SLOW_WHEN sigma_p.
    """

    name: str
    params: ExecutorParams
    vstar_factor: float | None = None
    slow: bool = False

    def speeds(self, config: RelayConfig, budget: np.ndarray) -> np.ndarray | None:
        """(m,) per-game speed for budgets ``budget`` (None: the params' own speed)."""
        if self.vstar_factor is None:
            return None
        v = self.vstar_factor * optimal_speed(config, budget)
        return np.clip(v, MIN_SPEED * config.sigma_p, config.sigma_p)

    def applies(self, config: RelayConfig, budget: np.ndarray) -> np.ndarray:
        """(m,) bool: games in which this candidate is played."""
        if not self.slow:
            return np.ones(budget.shape, dtype=bool)
        return optimal_speed(config, budget) < SLOW_WHEN * config.sigma_p


def optimal_speed(config: RelayConfig, budget: np.ndarray) -> np.ndarray:
    """v* = sqrt((1 - gamma) budget / c_pos) in R_com per step (inf where c_pos = 0)."""
    budget = np.maximum(np.asarray(budget, dtype=np.float64), 0.0)
    if config.c_pos <= 0:
        return np.full(budget.shape, np.inf)
    return np.sqrt((1.0 - config.gamma) * budget / config.c_pos)


def candidates(config: RelayConfig) -> list[Candidate]:
    """The candidate set of ``config``'s scenario (module docstring), the baseline first."""
    out = [Candidate("baseline", ExecutorParams())]
    hops: list[float | None] = [None]
    if config.directional:
        hops += [h * config.r_com for h in DIRECTIONAL_HOPS]
    elif config.jammer:
        hops += [h * config.r_com for h in JAMMER_HOPS]
    spread = config.directional
    sp = config.sigma_p
    for hop in hops:
        tag = "" if hop is None else f"/h{hop / config.r_com:g}"
        out.append(Candidate("jit" + tag, ExecutorParams(None, True, spread, hop)))
        out.append(
            Candidate(f"jit/v0.7{tag}", ExecutorParams(0.7 * sp, True, spread, hop), slow=True)
        )
        out.append(
            Candidate(f"jit/v*0.8{tag}", ExecutorParams(None, True, spread, hop), 0.8, slow=True)
        )
    return out
