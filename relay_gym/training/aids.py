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

Exchange bonus (reward iteration)
---------------------------------
While ``progress < share`` (default 1/3 of training) each step pays, per drone:

* ``receive`` (+0.25) to a drone that gets the message at this step (b_k goes 0 -> 1), whether
  from the sender base or from a drone;
* ``passed`` (+0.25) to the drone that passed it to that receiver;
* ``deliver`` (+1.0) to the drone that delivers it to the receiver base (w goes 0 -> 1).

From ``progress >= share`` on, every bonus is 0 and the training reward is the game's reward.

*Windows in episodes.* With ``episodes=N`` (and ``share=None``) the bonus is paid instead in the
first N episodes of each game of the training engine (each environment instance, as the paper's
runs counted it), whatever the run's progress: game g pays while fewer than N of its episodes
have started before the current one.

*Credit.* ``credit="team"`` (default) sums the step's bonuses of all drones into the team reward,
which every drone receives; ``credit="drone"`` pays each drone the team's game reward plus its own
bonus (``StepResult.drone_reward``, (n, K); the team reward of a centralized learner is still
the game reward plus all bonuses). SPEC.md allows either; the run's configuration names which.

*Who passed.* The engine only says that a link from the sender base or from some holder
H_t (holders before the step) reaches the drone; several may. The bonus credits exactly one
transmitter per receiving drone (and per delivery): among the candidates whose link succeeds at
the positions, orientations and jammer after the move (the ones the engine used), the one with
the largest SINR at the receiver; ties go to the sender base first, then to the lowest drone
index. When that transmitter is the sender base, no drone gets the ``passed`` bonus (the
receiver still gets ``receive``). A delivery by the sender base itself (possible only when
R <= R_com) pays no ``deliver`` bonus. In the isotropic, jammer-free game the largest SINR is
the nearest candidate.

Curriculum
----------
While ``progress < share`` the drones start on the band |y| <= h/2 of the start disc
B(p_c, rho), rho = 0.6 R, with h growing linearly from ``start * rho`` (default rho/2) at
progress 0 to ``end * rho`` (default 2 rho: the whole disc) at ``progress = share``; each drone's
position is drawn from the disc (SPEC.md's law: radius rho sqrt(u), uniform angle) and redrawn
until it lies in the band (rejection sampling, so the law is the disc's law conditioned on the
band). R, the antenna orientations and the jammer are drawn as in
:func:`relay_gym.core.initial_states.sample_initial_states`. From ``progress >= share`` on, the
states are the plain distribution (``sample_initial_states``).

With ``episodes=N`` (and ``share=None``) the widening is counted in each game's episodes instead
of the run's progress: the i-th episode (0-based) of a game starts on the band of width
h(i / N), and from its N-th episode on that game draws plain states.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from relay_gym.core.comms import link_succeeds, sinr
from relay_gym.core.config import RelayConfig
from relay_gym.core.engine import RelayEngine, StepResult
from relay_gym.core.initial_states import InitialStates, sample_initial_states

#: Index of the sender base in the transmitter axis of :func:`link_table` (drones are 1..K).
SENDER = 0


def check_progress(progress: float) -> float:
    """``progress`` as a float in [0, 1]; ``ValueError`` otherwise."""
    p = float(progress)
    if not np.isfinite(p) or not 0.0 <= p <= 1.0:
        raise ValueError(f"training progress: got {progress!r}; allowed: a number in [0, 1]")
    return p


def _check_share(name: str, share: float | None) -> None:
    if share is None:
        return
    if not isinstance(share, (int, float)) or isinstance(share, bool) or not 0.0 <= share <= 1.0:
        raise ValueError(f"{name}.share: got {share!r}; allowed: a number in [0, 1]")


def _check_window(name: str, share: float | None, episodes: int | None) -> None:
    """One window: ``share`` (progress) or ``episodes`` (per game), never both nor neither."""
    _check_share(name, share)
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


def _episode_window(
    share: float | None, episodes: int | None, progress: float, episode_number: np.ndarray
) -> np.ndarray:
    """(m,) bool: whether an aid acts in games whose current episode is ``episode_number``
    (0-based) at training progress ``progress``."""
    if episodes is None:
        return np.full(np.shape(episode_number), check_progress(progress) < share)
    return np.asarray(episode_number) < episodes


def link_table(engine: RelayEngine) -> tuple[np.ndarray, np.ndarray]:
    """SINR and link success from every transmitter to every receiver, at the engine's current
    positions, orientations and jammer (SPEC.md, "Communication", via :mod:`relay_gym.core.comms`).

    Returns ``(sinr, ok)``, both shaped (n, K + 1, K + 1): transmitter axis = sender base (0),
    then drones 1..K; receiver axis = drones 0..K-1, then the receiver base (K).
    """
    cfg = engine.config
    gain, dist2, jam_dist2 = engine.link_geometry()
    ok = link_succeeds(gain, dist2, jam_dist2, cfg.c_jam, cfg.sinr_threshold)
    return sinr(gain, dist2, jam_dist2, cfg.c_jam), ok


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
        _check_window("ExchangeBonus", self.share, self.episodes)
        if self.credit not in ("team", "drone"):
            raise ValueError(f"ExchangeBonus.credit: got {self.credit!r}; allowed: team, drone")

    def active(self, progress: float) -> bool:
        """Whether the bonus is paid at training progress ``progress`` (an episode window is
        decided per game: :meth:`games_paid`)."""
        if self.episodes is not None:
            check_progress(progress)
            return True
        return check_progress(progress) < self.share

    def games_paid(self, progress: float, episode_number: np.ndarray) -> np.ndarray:
        """(n,) bool: the games whose current episode (0-based ``episode_number``) is paid."""
        return _episode_window(self.share, self.episodes, progress, episode_number)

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
        _check_window("Curriculum", self.share, self.episodes)
        for name in ("start", "end"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
                raise ValueError(f"Curriculum.{name}: got {value!r}; allowed: a number > 0")

    def active(self, progress: float) -> bool:
        """Whether the states come from the band at training progress ``progress`` (an episode
        window is decided per game: :meth:`game_widths`)."""
        if self.episodes is not None:
            check_progress(progress)
            return True
        return check_progress(progress) < self.share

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
        half = 0.5 * self.width(progress) * 0.6 * states.R  # h / 2, (n,)
        return sample_band(states, half, rng)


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
        m = g.shape[0]
        radius = 0.6 * R[g] * np.sqrt(rng.uniform(size=m))
        angle = rng.uniform(0.0, 2 * np.pi, size=m)
        pos[g, k, 0] = 0.5 * R[g] + radius * np.cos(angle)
        pos[g, k, 1] = radius * np.sin(angle)
        bad[g, k] = np.abs(pos[g, k, 1]) > half[g, k]
    return InitialStates(states.R, pos, states.agent_phi, states.jammer_pos, states.jammer_vel)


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
            if np.isfinite(widths).any():
                half = 0.5 * widths * 0.6 * states.R  # inf: that game's curriculum is over
                states = sample_band(states, half, self._aid_rng)
        super().reset(states, index)

    def aid_shares(self) -> dict[str, float]:
        """The aids' state over the games now: ``shaping_on`` (share of games whose bonus is
        paid) and ``curriculum_progress`` (mean over games of the share of the band's widening
        done; 1 when the curriculum is off or over)."""
        bonus, cur = self.aids.bonus, self.aids.curriculum
        e = np.maximum(self.episode_number, 0)
        paid = 0.0 if bonus is None else float(np.mean(bonus.games_paid(self._progress, e)))
        if cur is None:
            done = 1.0
        elif cur.episodes is not None:
            done = float(np.mean(np.minimum(e / cur.episodes, 1.0)))
        else:
            done = 1.0 if cur.share == 0 else min(self._progress / cur.share, 1.0)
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
