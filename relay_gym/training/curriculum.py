"""The curriculum of SPEC.md ("Training aids"): easier initial states early in training. It only
chooses the initial states the trainer passes to ``engine.reset``; the game is unchanged.

While ``progress < share`` the drones start on the band |y| <= h/2 of the start disc
B(p_c, rho), rho = 0.6 R, with h growing linearly from ``start * rho`` (default rho/2) at
progress 0 to ``end * rho`` (default 2 rho: the whole disc) at ``progress = share``; each drone's
position is drawn from the disc (:func:`relay_gym.core.initial_states.sample_start_disc`) and
redrawn until it lies in the band (rejection sampling: the disc's law conditioned on the band).
R, the antenna orientations and the jammer are drawn as in
:func:`relay_gym.core.initial_states.sample_initial_states`, which gives the plain states from
``progress >= share`` on.

With ``episodes=N`` (and ``share=None``) the widening is counted in each game's episodes instead
of the run's progress: the i-th episode (0-based) of a game starts on the band of width
h(i / N), and from its N-th episode on that game draws plain states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import (
    START_DISC_RADIUS,
    InitialStates,
    sample_initial_states,
    sample_start_disc,
)
from relay_gym.training.aid_schedule import check_progress, check_window, window_open


@dataclass(frozen=True)
class Curriculum:
    """The curriculum of SPEC.md (module docstring): band width from ``start * rho`` to
    ``end * rho`` over the first ``share`` of training, then the plain distribution."""

    share: float | None = 0.5
    """Share of training (progress) over which the band widens; plain states afterwards
    (None: counted in ``episodes``)."""
    episodes: int | None = None
    """With ``share=None``: the band widens over the first ``episodes`` episodes of each game."""
    start: float = 0.5
    """Band width h at progress 0, in units of rho = 0.6 R (SPEC.md: rho / 2)."""
    end: float = 2.0
    """Band width h at progress = share, in units of rho (SPEC.md: 2 rho, the whole disc)."""

    def __post_init__(self) -> None:
        check_window("Curriculum", self.share, self.episodes)
        for name in ("start", "end"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
                raise ValueError(f"Curriculum.{name}: got {value!r}; allowed: a number > 0")

    def active(self, progress: float) -> bool:
        """Whether the states come from the band at training progress ``progress`` (an episode
        window is decided per game: :meth:`game_widths`)."""
        return window_open(self.share, self.episodes, progress)

    def width(self, progress: float) -> float:
        """Band width h / rho at ``progress`` (``end`` once the curriculum is over)."""
        p = check_progress(progress)
        if self.episodes is not None:
            return float(self.start)
        if p >= self.share:
            return float(self.end)
        return float(self.start + (self.end - self.start) * p / self.share)

    def game_widths(self, progress: float, episode_number: np.ndarray) -> np.ndarray:
        """(m,) band width h / rho of games starting episode ``episode_number`` (0-based);
        ``inf`` where the curriculum is over for that game (plain states)."""
        if self.episodes is None:
            w = self.width(progress) if self.active(progress) else np.inf
            return np.full(np.shape(episode_number), w, dtype=np.float64)
        e = np.asarray(episode_number, dtype=np.float64)
        w = self.start + (self.end - self.start) * e / self.episodes
        return np.where(e < self.episodes, w, np.inf)

    def widening_done(self, progress: float, episode_number: np.ndarray) -> float:
        """Mean over games (current episodes ``episode_number``, 0-based) of the share of the
        band's widening done at training progress ``progress``, in [0, 1]."""
        if self.episodes is not None:
            return float(np.mean(np.minimum(np.asarray(episode_number) / self.episodes, 1.0)))
        return 1.0 if self.share == 0 else min(progress / self.share, 1.0)

    def sample(
        self, config: RelayConfig, n: int, rng: np.random.Generator, progress: float
    ) -> InitialStates:
        """n initial states for training at ``progress`` (band states, or the plain ones)."""
        states = sample_initial_states(config, n, rng)
        if self.episodes is not None:
            raise ValueError(
                "Curriculum.sample: a curriculum counted in episodes needs each game's episode "
                "number (AidedEngine applies it)"
            )
        if not self.active(progress) or n == 0:
            return states
        return sample_band(states, band_half_width(self.width(progress), states.R), rng)


def band_half_width(width: float | np.ndarray, R: np.ndarray) -> np.ndarray:
    """(n,) h / 2 in R_com of bands of width ``width`` (h / rho; scalar or (n,)) in games of
    base distance ``R`` (n,); ``inf`` where ``width`` is (no band)."""
    return 0.5 * width * START_DISC_RADIUS * R


def sample_band(
    states: InitialStates, half_width: np.ndarray, rng: np.random.Generator
) -> InitialStates:
    """``states`` with every drone outside the band |y| <= half_width (n,) redrawn from the disc
    B(p_c, 0.6 R) until it is inside (R, orientations and jammer unchanged)."""
    pos = states.agent_pos.copy()  # (n, K, 2)
    R = states.R
    half = np.broadcast_to(np.asarray(half_width, dtype=np.float64)[:, None], pos.shape[:2])
    bad = np.abs(pos[..., 1]) > half  # (n, K)
    while bad.any():
        g, k = np.nonzero(bad)
        pos[g, k] = sample_start_disc(R[g], g.shape[0], rng)
        bad[g, k] = np.abs(pos[g, k, 1]) > half[g, k]
    return InitialStates(states.R, pos, states.agent_phi, states.jammer_pos, states.jammer_vel)
