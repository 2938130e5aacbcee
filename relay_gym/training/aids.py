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


def _check_share(name: str, share: float) -> None:
    if not isinstance(share, (int, float)) or isinstance(share, bool) or not 0.0 <= share <= 1.0:
        raise ValueError(f"{name}.share: got {share!r}; allowed: a number in [0, 1]")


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
    share: float = 1.0 / 3.0
    """The bonus is paid while progress < share, then never."""

    def __post_init__(self) -> None:
        for name in ("receive", "passed", "deliver"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ValueError(f"ExchangeBonus.{name}: got {value!r}; allowed: a number")
            if not np.isfinite(value):
                raise ValueError(f"ExchangeBonus.{name}: got {value!r}; must be finite")
        _check_share("ExchangeBonus", self.share)

    def active(self, progress: float) -> bool:
        """Whether the bonus is paid at training progress ``progress``."""
        return check_progress(progress) < self.share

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

    share: float = 0.5
    """Share of training (progress) over which the band widens; plain states afterwards."""
    start: float = 0.5
    """Band width h at progress 0, in units of rho = 0.6 R (SPEC.md: rho / 2)."""
    end: float = 2.0
    """Band width h at progress = share, in units of rho (SPEC.md: 2 rho, the whole disc)."""

    def __post_init__(self) -> None:
        _check_share("Curriculum", self.share)
        for name in ("start", "end"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
                raise ValueError(f"Curriculum.{name}: got {value!r}; allowed: a number > 0")

    def active(self, progress: float) -> bool:
        """Whether the states come from the band at training progress ``progress``."""
        return check_progress(progress) < self.share

    def width(self, progress: float) -> float:
        """Band width h / rho at ``progress`` (``end`` once the curriculum is over)."""
        p = check_progress(progress)
        if p >= self.share:
            return float(self.end)
        return float(self.start + (self.end - self.start) * p / self.share)

    def sample(
        self, config: RelayConfig, n: int, rng: np.random.Generator, progress: float
    ) -> InitialStates:
        """n initial states for training at ``progress`` (band states, or the plain ones)."""
        states = sample_initial_states(config, n, rng)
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
    ``last_bonus`` (n, K) and ``last_game_reward`` (n,) of the latest step.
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

    @property
    def progress(self) -> float:
        """Training progress in [0, 1] that drives the aids' schedules."""
        return self._progress

    @progress.setter
    def progress(self, value: float) -> None:
        self._progress = check_progress(value)

    def reset(self, states: InitialStates, index: Any = None) -> None:
        cur = self.aids.curriculum
        if cur is not None and cur.active(self._progress) and len(states) > 0:
            half = 0.5 * cur.width(self._progress) * 0.6 * states.R
            states = sample_band(states, half, self._aid_rng)
        super().reset(states, index)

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
        self.last_bonus = bonus.drone_bonus(self, holds_before, result.terminated, self._progress)
        self.last_game_reward = result.reward
        return replace(result, reward=result.reward + self.last_bonus.sum(axis=1))
