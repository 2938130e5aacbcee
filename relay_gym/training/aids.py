"""Training aids of SPEC.md ("Training aids"): the exchange bonus and the curriculum.

Both are layers on top of the batched engine (:class:`relay_gym.core.engine.RelayEngine`), pure
numpy over arrays shaped (n_games, K, ...), independent of any RL framework, and both are driven
by a *training progress* value ``progress`` in [0, 1] that the training loop sets (fraction of
the run's game steps done). Neither touches the engine's state, its reward, V or the per-episode
metrics: the bonus is a separate array the trainer adds to the reward it learns from, and the
curriculum only chooses the initial states the trainer passes to ``engine.reset``.

API summary
-----------
::

    from relay_gym.training.aids import ExchangeBonus, Curriculum, TrainingAids

    bonus = ExchangeBonus(receive=0.25, passed=0.25, deliver=1.0, share=1/3)
    holds_before = engine.holds.copy()            # (n, K) bool, BEFORE engine.step
    result = engine.step(dp, dphi)
    b = bonus.drone_bonus(engine, holds_before, result.terminated, progress)   # (n, K)
    team_reward = result.reward + b.sum(axis=1)   # team reward: bonuses summed (SPEC.md)
    # (call drone_bonus before any autoreset of the ended games: it reads the post-step state)

    curriculum = Curriculum(share=0.5, start=0.5, end=2.0)
    states = curriculum.sample(config, n, rng, progress)   # InitialStates for engine.reset

    aids = TrainingAids(bonus=bonus, curriculum=curriculum)   # both, or None for "off"
    aids = TrainingAids.from_dict({"bonus": {...}, "curriculum": {...}})  # hyperparameter file

    # or both at once, as an engine: a RelayEngine whose reset() applies the curriculum to the
    # states it is given and whose step() returns the shaped team reward in StepResult.reward
    engine = AidedEngine(config, n, aids, seed=0)
    engine.progress = 0.2                         # set by the training loop's schedule
    result = engine.step(dp, dphi)                # result.reward = game reward + bonuses
    engine.last_bonus                             # (n, K) the step's per-drone bonuses
    engine.value, engine.episode_metrics()        # unchanged: the true game's V and metrics

Where each part lives: :mod:`relay_gym.training.exchange_bonus` (the bonus and who gets it),
:mod:`relay_gym.training.curriculum` (the band states), :mod:`relay_gym.training.aid_schedule`
(the windows: a share of training or a number of episodes per game); this module combines them
(:class:`TrainingAids`, :class:`AidedEngine`) and keeps their public names importable from here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine, StepResult
from relay_gym.core.initial_states import InitialStates
from relay_gym.training.aid_schedule import check_progress
from relay_gym.training.curriculum import Curriculum, band_half_width, sample_band
from relay_gym.training.exchange_bonus import SENDER, ExchangeBonus, link_table

__all__ = [
    "SENDER",
    "AidedEngine",
    "Curriculum",
    "ExchangeBonus",
    "TrainingAids",
    "check_progress",
    "link_table",
    "sample_band",
]


@dataclass(frozen=True)
class TrainingAids:
    """The aids a training env applies; ``None`` means that aid is off."""

    bonus: ExchangeBonus | None = None
    curriculum: Curriculum | None = None

    @staticmethod
    def from_dict(spec: Mapping[str, Any] | None) -> TrainingAids:
        """From a hyperparameter mapping ``{"bonus": {...} | true | null,
        "curriculum": {...} | true | null}``; unknown keys are a ``ValueError``."""
        if not spec:
            return TrainingAids()
        unknown = sorted(set(spec) - {"bonus", "curriculum"})
        if unknown:
            raise ValueError(f"aids: unknown keys {unknown}; allowed: 'bonus', 'curriculum'")

        def build(cls: type, value: Any, name: str) -> Any:
            if value is None or value is False:
                return None
            if value is True:
                return cls()
            if not isinstance(value, Mapping):
                raise ValueError(f"aids.{name}: got {value!r}; expected a mapping, true or null")
            try:
                return cls(**value)
            except TypeError as exc:
                raise ValueError(f"aids.{name}: {exc}") from None

        return TrainingAids(
            bonus=build(ExchangeBonus, spec.get("bonus"), "bonus"),
            curriculum=build(Curriculum, spec.get("curriculum"), "curriculum"),
        )

    def as_dict(self) -> dict[str, Any]:
        """The inverse of :meth:`from_dict` (for config.yaml)."""
        return {
            "bonus": asdict(self.bonus) if self.bonus else None,
            "curriculum": asdict(self.curriculum) if self.curriculum else None,
        }

    @property
    def any(self) -> bool:
        """Whether any aid is on."""
        return self.bonus is not None or self.curriculum is not None


class AidedEngine(RelayEngine):
    """A :class:`RelayEngine` with the training aids applied (module docstring).

    ``reset(states, index)`` moves the given states' drones into the curriculum's band while the
    curriculum is active (R, orientations and jammer kept; the redraws use this engine's own
    generator, seeded by ``seed``); ``step`` returns the game's reward plus the step's bonuses,
    summed over the drones, in ``StepResult.reward`` while the bonus is active. Everything else
    (state, ``value``, ``episode_metrics``, ``cost``) is the plain engine's.

    Attributes: ``aids``, ``progress`` (training progress in [0, 1], set by the trainer),
    ``episode_number`` (n,) the 0-based number of each game's current episode (counted by
    ``reset``: the episode windows of the aids), ``last_bonus`` (n, K) and ``last_game_reward``
    (n,) of the latest step. With ``credit="drone"`` the step's ``StepResult.drone_reward`` is
    the game reward plus each drone's own bonus.
    """

    def __init__(
        self, config: RelayConfig, n_envs: int, aids: TrainingAids, seed: int | None = None
    ) -> None:
        super().__init__(config, n_envs)
        self.aids = aids
        self._progress = 0.0
        self._aid_rng = np.random.default_rng(seed)
        self.last_bonus = np.zeros((self.n_envs, self.n_agents))
        self.last_game_reward = np.zeros(self.n_envs)
        self.episode_number = np.full(self.n_envs, -1, dtype=np.int64)

    @property
    def progress(self) -> float:
        """Training progress in [0, 1] that drives the aids' schedules."""
        return self._progress

    @progress.setter
    def progress(self, value: float) -> None:
        self._progress = check_progress(value)

    def reset(self, states: InitialStates, index: Any = None) -> None:
        idx = self._indices(index)
        if len(states) == idx.shape[0]:  # else the plain engine refuses the call below
            self.episode_number[idx] += 1
        cur = self.aids.curriculum
        if cur is not None and cur.active(self._progress) and len(states) > 0:
            widths = cur.game_widths(self._progress, self.episode_number[idx])
            if np.isfinite(widths).any():  # inf: that game's curriculum is over
                half = band_half_width(widths, states.R)
                states = sample_band(states, half, self._aid_rng)
        super().reset(states, index)

    def aid_shares(self) -> dict[str, float]:
        """The aids' state over the games now: ``shaping_on`` (share of games whose bonus is
        paid) and ``curriculum_progress`` (mean over games of the share of the band's widening
        done; 1 when the curriculum is off or over)."""
        bonus, cur = self.aids.bonus, self.aids.curriculum
        e = np.maximum(self.episode_number, 0)
        paid = 0.0 if bonus is None else float(np.mean(bonus.games_paid(self._progress, e)))
        done = 1.0 if cur is None else cur.widening_done(self._progress, e)
        return {"shaping_on": paid, "curriculum_progress": done}

    def step(
        self, dp: np.ndarray, dphi: np.ndarray | None = None, rng: np.random.Generator | None = None
    ) -> StepResult:
        bonus = self.aids.bonus
        if bonus is None or not bonus.active(self._progress):
            result = super().step(dp, dphi, rng)
            self.last_bonus = np.zeros((self.n_envs, self.n_agents))
            self.last_game_reward = result.reward
            return result
        holds_before = self.holds.copy()
        result = super().step(dp, dphi, rng)
        b = bonus.drone_bonus(self, holds_before, result.terminated, self._progress)
        paid = bonus.games_paid(self._progress, np.maximum(self.episode_number, 0))
        self.last_bonus = b * paid[:, None]
        self.last_game_reward = result.reward
        team = result.reward + self.last_bonus.sum(axis=1)
        if bonus.credit == "drone":
            per_drone = result.reward[:, None] + self.last_bonus
            return replace(result, reward=team, drone_reward=per_drone)
        return replace(result, reward=team)
