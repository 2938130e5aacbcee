"""When a training aid acts (SPEC.md, "Training aids"): its *window*.

A window is either a share of training, ``share`` in [0, 1], compared with the run's *training
progress* (the fraction of its game steps done, in [0, 1], set by the training loop): the aid
acts while progress < share; or a number of episodes, ``episodes`` >= 1, counted per game of the
training engine: the aid acts in a game's first ``episodes`` episodes (0-based episode numbers
0..episodes-1), whatever the run's progress. An aid has exactly one of the two.
"""

from __future__ import annotations

import numpy as np


def check_progress(progress: float) -> float:
    """``progress`` as a float in [0, 1]; ``ValueError`` otherwise."""
    p = float(progress)
    if not np.isfinite(p) or not 0.0 <= p <= 1.0:
        raise ValueError(f"training progress: got {progress!r}; allowed: a number in [0, 1]")
    return p


def check_window(name: str, share: float | None, episodes: int | None) -> None:
    """One window: ``share`` (progress) or ``episodes`` (per game), never both nor neither;
    ``ValueError`` naming ``name`` (the aid) otherwise."""
    if share is not None and (
        not isinstance(share, (int, float)) or isinstance(share, bool) or not 0.0 <= share <= 1.0
    ):
        raise ValueError(f"{name}.share: got {share!r}; allowed: a number in [0, 1]")
    if episodes is not None:
        if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
            raise ValueError(f"{name}.episodes: got {episodes!r}; allowed: an integer >= 1")
        if share is not None:
            raise ValueError(
                f"{name}: give share (a share of training) or episodes (per game), not both; "
                f"set share: null to count the window in episodes"
            )
    elif share is None:
        raise ValueError(f"{name}: share is null, so episodes is needed (an integer >= 1)")


def window_open(share: float | None, episodes: int | None, progress: float) -> bool:
    """Whether the window may be open at training progress ``progress``: progress < share, or
    always for a window in episodes (decided per game: :func:`games_in_window`)."""
    p = check_progress(progress)
    return True if episodes is not None else p < share


def games_in_window(
    share: float | None, episodes: int | None, progress: float, episode_number: np.ndarray
) -> np.ndarray:
    """(m,) bool: whether the window is open in games whose current episode is
    ``episode_number`` (0-based) at training progress ``progress``."""
    if episodes is None:
        return np.full(np.shape(episode_number), check_progress(progress) < share)
    return np.asarray(episode_number) < episodes
