"""The exchange bonus of SPEC.md ("Training aids", the reward iteration): extra reward for the
message's hand-overs, paid to the trainer beside the game's reward (never into it, nor into V
or the per-episode metrics); docs/explanation/aids.md says why.

While ``progress < share`` (default 1/3 of training) each step pays, per drone: ``receive``
(+0.25) to a drone that gets the message (b_k goes 0 -> 1), from the sender base or a drone;
``passed`` (+0.25) to the drone that passed it to that receiver; ``deliver`` (+1.0) to the drone
that delivers it (w goes 0 -> 1). Then every bonus is 0. With ``episodes=N`` (and
``share=None``) it is paid instead in the first N episodes of each game of the training engine
(each environment instance, as the paper's runs counted it), whatever the run's progress
(:mod:`relay_gym.training.aid_schedule`).

*Credit.* ``credit="team"`` (default) sums the step's bonuses of all drones into the team reward,
which every drone receives; ``credit="drone"`` pays each drone the team's game reward plus its own
bonus (``StepResult.drone_reward``, (n, K); a centralized learner's team reward is still the game
reward plus all bonuses). SPEC.md allows either; the run's configuration names which.

*Who passed.* The engine only says that a link from the sender base or some holder H_t reaches
the drone; the bonus credits exactly one transmitter per receiving drone (and per delivery):
among the candidates whose link succeeds after the move (as the engine's rule used them), the
one with the largest SINR at the receiver (the nearest, isotropic and jammer-free); ties go to
the sender base, then the lowest drone index. No ``passed`` bonus when it is the sender base
(the receiver still gets ``receive``), and a delivery by the sender base itself (R <= R_com)
pays no ``deliver``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relay_gym.core.comms import sinr
from relay_gym.core.engine import RelayEngine
from relay_gym.training.aid_schedule import check_window, games_in_window, window_open

#: Index of the sender base in the transmitter axis of :func:`link_table` (drones are 1..K).
SENDER = 0


def link_table(engine: RelayEngine) -> tuple[np.ndarray, np.ndarray]:
    """SINR and link success from every transmitter to every receiver, at the engine's current
    positions, orientations and jammer: :func:`relay_gym.core.comms.sinr` and the engine's
    :meth:`~relay_gym.core.engine.RelayEngine.link_success`.

    Returns ``(sinr, ok)``, both shaped (n, K + 1, K + 1): transmitter axis = sender base (0),
    then drones 1..K; receiver axis = drones 0..K-1, then the receiver base (K).
    """
    ok = engine.link_success()
    gain, dist2, jam_dist2 = engine.link_geometry()
    return sinr(gain, dist2, jam_dist2, engine.config.c_jam), ok


@dataclass(frozen=True)
class ExchangeBonus:
    """The exchange bonus of SPEC.md (module docstring): values per event and the share of
    training (progress) during which it is paid."""

    receive: float = 0.25
    """Paid to a drone that receives the message at this step."""
    passed: float = 0.25
    """Paid to the drone that passed it (the largest-SINR holder; none if the sender base)."""
    deliver: float = 1.0
    """Paid to the drone that delivers the message to the receiver base."""
    share: float | None = 1.0 / 3.0
    """The bonus is paid while progress < share, then never (None: counted in ``episodes``)."""
    episodes: int | None = None
    """With ``share=None``: paid in the first ``episodes`` episodes of each game."""
    credit: str = "team"
    """"team": bonuses summed into the team reward; "drone": each drone its own bonus."""

    def __post_init__(self) -> None:
        for name in ("receive", "passed", "deliver"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ValueError(f"ExchangeBonus.{name}: got {value!r}; allowed: a number")
            if not np.isfinite(value):
                raise ValueError(f"ExchangeBonus.{name}: got {value!r}; must be finite")
        check_window("ExchangeBonus", self.share, self.episodes)
        if self.credit not in ("team", "drone"):
            raise ValueError(f"ExchangeBonus.credit: got {self.credit!r}; allowed: team, drone")

    def active(self, progress: float) -> bool:
        """Whether the bonus is paid at training progress ``progress`` (an episode window is
        decided per game: :meth:`games_paid`)."""
        return window_open(self.share, self.episodes, progress)

    def games_paid(self, progress: float, episode_number: np.ndarray) -> np.ndarray:
        """(n,) bool: the games whose current episode (0-based ``episode_number``) is paid."""
        return games_in_window(self.share, self.episodes, progress, episode_number)

    def drone_bonus(
        self,
        engine: RelayEngine,
        holds_before: np.ndarray,
        delivered: np.ndarray,
        progress: float,
    ) -> np.ndarray:
        """(n, K) bonus of each drone for the step the engine has just played.

        Args:
            engine: the engine right after ``step`` (before any reset of ended games).
            holds_before: (n, K) bool, ``engine.holds`` copied before the step (H_t).
            delivered: (n,) bool, the step's deliveries (``StepResult.terminated``).
            progress: training progress in [0, 1]; all zeros once ``progress >= share``.
        """
        n, K = engine.n_envs, engine.n_agents
        out = np.zeros((n, K))
        if not self.active(progress):
            return out
        holds_before = np.asarray(holds_before, dtype=bool)
        delivered = np.asarray(delivered, dtype=bool)
        if holds_before.shape != (n, K) or delivered.shape != (n,):
            raise ValueError(
                f"ExchangeBonus.drone_bonus: holds_before {holds_before.shape} and delivered "
                f"{delivered.shape}; expected {(n, K)} and {(n,)}"
            )
        received = engine.holds & ~holds_before  # (n, K)
        if not received.any() and not delivered.any():
            return out
        s, ok = link_table(engine)
        sending = np.concatenate([np.ones((n, 1), dtype=bool), holds_before], axis=1)
        # candidate score: SINR where the link holds and the transmitter sends, else -inf;
        # argmax picks the first maximum: the sender base, then the lowest drone index
        score = np.where(ok & sending[:, :, None], s, -np.inf)  # (n, tx, rx)
        best = np.argmax(score, axis=1)  # (n, K + 1) transmitter per receiver
        out += self.receive * received
        g, k = np.nonzero(received)
        passer = best[g, k]
        by_drone = passer != SENDER
        np.add.at(out, (g[by_drone], passer[by_drone] - 1), self.passed)
        gd = np.flatnonzero(delivered)
        deliverer = best[gd, K]
        by_drone = deliverer != SENDER
        np.add.at(out, (gd[by_drone], deliverer[by_drone] - 1), self.deliver)
        return out
