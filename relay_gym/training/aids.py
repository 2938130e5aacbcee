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

    # a resumed run continues the episode windows: each game's finished episodes are saved
    done = engine.episodes_done()                 # (n,) int, in the checkpoint
    engine.resume_episodes(done)                  # in the resumed run, before its resets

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
    "aid_state",
    "counts_episodes",
    "episodes_extra",
    "read_episodes",
    "resume_batch",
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


def counts_episodes(aids: TrainingAids) -> bool:
    """Whether an aid of ``aids`` has a window counted in episodes per game (its schedule then
    depends on each game's episode count, not only on the training progress)."""
    return any(a is not None and a.episodes is not None for a in (aids.bonus, aids.curriculum))


def aid_state(
    aids: TrainingAids, progress: float, episodes: np.ndarray | None = None
) -> dict[str, float]:
    """The aids' state at training progress ``progress`` over the games whose current episodes
    are ``episodes`` (0-based; a game not yet started counts as episode 0): ``shaping_on``,
    the share of those games whose exchange bonus is paid (0 when it is off), and
    ``curriculum_progress``, the mean over them of the share of the band's widening done
    (:meth:`Curriculum.widening_done`; 1 when the curriculum is off or over). With no games
    (``episodes`` None or empty) an aid counted in episodes has no value and is left out."""
    e = None if episodes is None else np.maximum(np.asarray(episodes, dtype=np.int64), 0)
    known = e is not None and e.size > 0
    e = e if known else np.zeros(1, dtype=np.int64)  # a share window reads no episode number
    bonus, cur = aids.bonus, aids.curriculum
    out: dict[str, float] = {}
    if bonus is None:
        out["shaping_on"] = 0.0
    elif bonus.episodes is None or known:
        out["shaping_on"] = float(np.mean(bonus.games_paid(progress, e)))
    if cur is None:
        out["curriculum_progress"] = 1.0
    elif cur.episodes is None or known:
        out["curriculum_progress"] = float(cur.widening_done(progress, e))
    return out


#: The key of a checkpoint's model metadata (``extra``) holding its games' finished episodes.
EPISODES_KEY = "aid_episodes"
#: The warning of a resume from a checkpoint without them ({steps}: its game steps).
NO_EPISODES = ("the checkpoint at {steps:,} game steps has no episode counts (written before "
               "they were kept): every game's count restarts at 0, so the aids counted in "
               "episodes act again")  # fmt: skip


def episodes_extra(counts: Mapping[str, Any]) -> dict[str, Any]:
    """``{EPISODES_KEY: {batch: [finished episodes of each game]}}`` for a checkpoint's model
    metadata (no batch yet: an empty mapping, which a resume reads as nothing to continue)."""
    return {EPISODES_KEY: {str(k): [int(x) for x in v] for k, v in counts.items()}}


def read_episodes(model: Any) -> dict[str, np.ndarray] | None:
    """The counts :func:`episodes_extra` put into the metadata of the model file ``model``
    (None when it holds none)."""
    import json

    from relay_gym.models.formats import meta_path

    try:
        counts = json.loads(meta_path(model).read_text())["extra"][EPISODES_KEY]
        return {str(k): np.asarray(v, dtype=np.int64).reshape(-1) for k, v in counts.items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def resume_batch(engine: AidedEngine, counts: Mapping[str, Any], batch: str) -> None:
    """``engine.resume_episodes(counts[batch])``; ``ValueError`` naming the batches the counts
    have when ``batch`` is not one."""
    if batch not in counts:
        raise ValueError(f"resume: the checkpoint's episode counts are of {sorted(counts)}, "
                         f"not of {batch!r}")  # fmt: skip
    engine.resume_episodes(counts[batch])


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
    the game reward plus each drone's own bonus. :meth:`episodes_done` and
    :meth:`resume_episodes` carry the episode counts over a checkpoint.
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
        """The aids' state over the games now (:func:`aid_state`): ``shaping_on`` (share of
        games whose bonus is paid) and ``curriculum_progress`` (mean over games of the share
        of the band's widening done; 1 when the curriculum is off or over)."""
        return aid_state(self.aids, self._progress, self.episode_number)

    def episodes_done(self) -> np.ndarray:
        """(n,) int: the episodes each game has finished (the one in progress not counted; a
        game that has ended and awaits its reset counts it): what a checkpoint saves."""
        return self.episode_number + self.done.astype(np.int64)

    def resume_episodes(self, done: Any) -> None:
        """Continue each game's episode count after ``done`` (n,) finished episodes (a
        checkpoint's :meth:`episodes_done`): game g's next reset starts its episode number
        ``done[g]``. Call it before the games' first reset, or reset them all afterwards
        (an episode in progress would keep number ``done[g] - 1``). ``ValueError`` for a
        wrong length or a negative count."""
        counts = np.asarray(done)
        ok = counts.shape == (self.n_envs,) and np.issubdtype(counts.dtype, np.integer)
        if not ok or (counts < 0).any():
            raise ValueError(
                f"AidedEngine.resume_episodes: got {counts.size} counts ({counts.dtype}) for "
                f"{self.n_envs} games; allowed: one integer >= 0 per game"
            )
        self.episode_number = counts.astype(np.int64) - 1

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
