"""The seeding rule of every batched view: game i of a batch is seeded ``seed + i``.

Each game of a batch draws its initial states from its own ``np.random.Generator``; seeding the
batch with an integer ``s`` seeds game i with ``s + i`` (``np.random.default_rng(s + i)``, which is
what Gymnasium's ``reset(seed=s + i)`` gives a single env). So game i of
:class:`~relay_gym.envs.vector_env.RelayVectorEnv`, of the SB3 VecEnvs and of the TorchRL env plays
the episodes of :class:`~relay_gym.envs.env.RelayEnv` reset with ``seed + i``, whatever the other
games do. A single-game view (``RelayEnv``, the PettingZoo view) is the batch of one: seed s.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import InitialStates, sample_initial_states


def check_seed(seed: object, where: str) -> int | None:
    """``seed`` as a Python int (None passes); ``ValueError`` naming ``where`` unless it is a
    non-negative integer."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"{where}: got {seed!r}; allowed: None or an integer >= 0")
    return int(seed)


class GameGenerators:
    """One generator per game of a batch of ``n`` (module docstring); unseeded until seeded."""

    def __init__(self, n: int, seed: int | None = None) -> None:
        self.n = n
        self.rngs: list[np.random.Generator] = [np.random.default_rng() for _ in range(n)]
        if seed is not None:
            self.seed(seed)

    def seed(self, seed: int | Sequence[int | None], index: np.ndarray | None = None) -> None:
        """Seed the games at ``index`` (all if None): an integer s gives game ``index[j]`` the
        seed ``s + index[j]``; a sequence gives one seed per selected game (None keeps it)."""
        games = np.arange(self.n) if index is None else np.asarray(index)
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            base = check_seed(seed, "seed")
            seeds: list[int | None] = [base + int(g) for g in games]  # type: ignore[operator]
        else:
            seeds = [check_seed(s, "seed") for s in seed]
            if len(seeds) != games.shape[0]:
                raise ValueError(
                    f"seed: got {len(seeds)} seeds; expected {games.shape[0]} (one per game)"
                )
        for g, s in zip(games.tolist(), seeds, strict=True):
            if s is not None:
                self.rngs[g] = np.random.default_rng(s)

    def draw(self, config: RelayConfig, index: np.ndarray | None = None) -> InitialStates:
        """One initial state per game at ``index`` (all if None), each from its own generator."""
        games = range(self.n) if index is None else np.asarray(index).tolist()
        return InitialStates.concatenate(
            [sample_initial_states(config, 1, self.rngs[g]) for g in games]
        )
