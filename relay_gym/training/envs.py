"""The SB3 training VecEnvs: the slot and game views over an :class:`AidedEngine`.

:func:`training_vec_env` builds :func:`relay_gym.envs.sb3_vec_env.slot_vec_env` or
:func:`~relay_gym.envs.sb3_vec_env.game_vec_env` and puts under it an
:class:`~relay_gym.training.aids.AidedEngine`, so the training aids (exchange bonus and
curriculum) act on its games while ``progress < share``; with no aids it is the plain engine's
behaviour. ``set_progress(p)`` (or ``env_method("set_progress", p)``) sets the training progress
in [0, 1] that drives both schedules.

At the end of each episode the first slot of the game (slot ``g * K`` in the slot view) carries,
besides the VecEnv's ``episode_metrics`` (the true game's success, T_del, D_tot, V, budget),
``info["is_success"]`` (so SB3 and rl-zoo3 log ``rollout/success_rate``), and its SB3
``info["episode"]`` record gets the same metrics; ``episode["r"]`` is the return of the reward
the learner saw (bonuses included while they are paid).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.envs.sb3_vec_env import RelayGameVecEnv, RelaySlotVecEnv
from relay_gym.training.aids import AidedEngine, TrainingAids

VIEWS = ("slot", "game")


class _AidsMixin:
    """Puts an AidedEngine under a relay VecEnv and adds the success flag to the episode info."""

    engine: Any
    _spg: int

    def _install_aids(self, aids: TrainingAids, seed: int | None) -> None:
        self.aids = aids
        # the engine is replaced before any reset, so no game state is lost
        self.engine = AidedEngine(self.config, self.n_games, aids, seed=seed)  # type: ignore[attr-defined]

    def set_progress(self, progress: float) -> None:
        """Set the training progress in [0, 1] that drives the aids' schedules."""
        self.engine.progress = progress

    @property
    def progress(self) -> float:
        return float(self.engine.progress)

    def _end_episodes(self, games: np.ndarray, truncated: np.ndarray, obs: np.ndarray,
                      infos: list[dict]) -> None:  # fmt: skip
        super()._end_episodes(games, truncated, obs, infos)  # type: ignore[misc]
        for g in np.asarray(games).tolist():
            first = infos[g * self._spg]
            metrics = first["episode_metrics"]
            first["is_success"] = bool(metrics["success"])
            if "episode" in first:
                first["episode"] = {**first["episode"], **metrics}


class TrainingSlotVecEnv(_AidsMixin, RelaySlotVecEnv):
    """The slot view (one slot per drone) with the training aids."""


class TrainingGameVecEnv(_AidsMixin, RelayGameVecEnv):
    """The game view (one slot per game, joint action) with the training aids."""


def training_vec_env(
    view: str,
    n_games: int,
    config: RelayConfig,
    *,
    action_type: str,
    aids: TrainingAids | None = None,
    observation: str = "local",
    with_global_state: bool = False,
    seed: int | None = None,
) -> TrainingSlotVecEnv | TrainingGameVecEnv:
    """A training VecEnv of ``n_games`` games of ``config`` in ``view`` ("slot" or "game")."""
    aids = aids or TrainingAids()
    aid_seed = None if seed is None else int(seed) + 7919  # the curriculum's own stream
    if view == "slot":
        env: Any = TrainingSlotVecEnv(
            n_games,
            config=config,
            action_type=action_type,
            observation=observation,
            with_global_state=with_global_state,
            seed=seed,
        )
    elif view == "game":
        env = TrainingGameVecEnv(n_games, config=config, action_type=action_type, seed=seed)
    else:
        raise ValueError(f"view: got {view!r}; allowed: {', '.join(VIEWS)}")
    env._install_aids(aids, aid_seed)
    return env
