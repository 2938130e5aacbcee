"""The baseline executor: turns relay plans into actions, step by step, from the real engine state.

Rules (one step, every game at once; "stage" = the highest chain position whose drone holds the
message, -1 before the retriever holds it):

* Passive drones, and chain drones that have passed the message on (position < stage), stay
  and keep their antenna still: they pay nothing.
* The retriever, before it holds the message, flies to its retrieval point; in jammed scenarios
  it heads straight for the sender instead (the jammer shrinks the range, so the retrieval point
  is no promise). Once at its retrieval point without the message it flies on to the sender.
  Where the sender already reaches it (the engine's link test, jammer as it is now) it stays.
* Chain drones that wait for the message fly at sigma_p to their relay point and wait there.
* The carrier (the drone at the stage) flies towards its target (the next drone's relay point, or
  the receiver for the last one) until it is within R_com of it. When it is there and the link
  has not succeeded (next drone late, jammer, antenna), it flies on towards the next drone's
  *actual* position (or the receiver) until the hand-over happens; at distance 0 every link
  succeeds, so the chain cannot stall forever. A carrier that is there and whose link would
  already succeed now (the engine's link test, to where the next drone will be after its own
  move, antenna and jammer as they are) stays instead: the hand-over happens without moving.
* Motion steps are sigma_p long, shortened to land exactly on a goal.
* Directional scenarios: every chain drone that still has to transmit turns its antenna towards
  its next receiver (the next drone's relay point; for the carrier, the next drone's actual
  position or the receiver), at most sigma_phi per step and as late as it can (deferred steering):
  with L a lower bound on the steps until its hand-over (its own flight plus the carrying distances
  of the drones before it, one step per hand-over at least), it turns
  clip(|delta| - (L - 1) sigma_phi, 0, sigma_phi) this step, so the last turns are full ones and
  it is aligned when the hand-over can first happen. A drone whose antenna as it is already gives
  the link at its planned hand-over (R_com short of the next receiver along its aim; the
  engine's link test) does not turn at all; if the hand-over then fails, it turns from there.
* Variants (:class:`ExecutorParams`, per game; the defaults are the paper's rules above, used by
  the baseline): ``speed`` (step length of the retriever and the carrier, below sigma_p where a
  small budget makes slower flight worth it), ``just_in_time`` (a chain drone that waits for the
  message flies to its relay point at the speed that gets it there when, by the lower bound L of
  its predecessor's hand-over, the message can first arrive, instead of at sigma_p),
  ``spread_turns`` (an antenna turn is spread evenly over the L steps left, |delta| / L a step,
  instead of deferred: the steering cost is quadratic) and ``hop_range`` (the hop range the
  plan assumes: relay points, and the carrier's "within range" distance; R_com in the paper).
* Re-planning: every plan has a deadline (1.5 times its own estimate of the steps it needs, plus
  ``REPLAN_SLACK``); a game still undelivered at its deadline is re-planned from its current state
  (holders count as retrieved), with a new deadline.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from relay_gym.baseline.planner import Plan, plan_games
from relay_gym.core.comms import directional_gain, link_succeeds, wrap_angle
from relay_gym.core.engine import RelayEngine

#: Steps added to 1.5 x a plan's estimated duration before it is re-planned.
REPLAN_SLACK = 10
#: The executor's per-game arrays (leading axis: the engine's games).
_GAME_FIELDS = (
    "chain", "rank", "point", "length", "deadline", "n_replans", "waited",
    "speed", "just_in_time", "spread_turns", "hop_range",
)  # fmt: skip
_AT = 1e-9


def _toward(frm: np.ndarray, to: np.ndarray, stop: np.ndarray | float, step: float) -> np.ndarray:
    """Displacement (..., 2) from ``frm`` towards ``to`` that ends ``stop`` short of it, at most
    ``step`` long; zero when already within ``stop``."""
    delta = to - frm
    dist = np.hypot(delta[..., 0], delta[..., 1])
    length = np.clip(dist - stop, 0.0, step)
    scale = np.where(dist > 0, length / np.where(dist > 0, dist, 1.0), 0.0)
    return delta * scale[..., None]


@dataclass(frozen=True)
class ExecutorParams:
    """One variant of the executor's rules (module docstring, "Variants"); defaults: the paper's.

    Attributes:
        speed: step length in R_com of the retriever and the carrier (None: sigma_p).
        just_in_time: waiting chain drones time their flight to the message's earliest arrival.
        spread_turns: antenna turns spread evenly over the steps left instead of deferred.
        hop_range: hop range in R_com assumed by the plan (None: R_com).
    """

    speed: float | None = None
    just_in_time: bool = False
    spread_turns: bool = False
    hop_range: float | None = None


class PlanExecutor:
    """Holds the plans of the n games of one engine and computes their actions.

    Every game has its own :class:`ExecutorParams` (all the paper's rules until
    :meth:`set_params`)."""

    def __init__(self, engine: RelayEngine) -> None:
        self.engine = engine
        cfg = engine.config
        n, K = engine.n_envs, engine.n_agents
        self.chain = np.full((n, K), -1, dtype=np.int64)
        self.rank = np.full((n, K), -1, dtype=np.int64)
        self.point = np.zeros((n, K, 2))
        self.length = np.ones(n, dtype=np.int64)
        self.deadline = np.zeros(n, dtype=np.int64)
        self.n_replans = np.zeros(n, dtype=np.int64)
        self.waited = np.zeros((n, K), dtype=bool)  # at its point last step, still no message
        self._jam = cfg.jammer
        self._dir = cfg.directional
        self.speed = np.full(n, cfg.sigma_p)  # (n,) per-game parameters
        self.just_in_time = np.zeros(n, dtype=bool)
        self.spread_turns = np.zeros(n, dtype=bool)
        self.hop_range = np.full(n, cfg.r_com)

    def take(self, engine: RelayEngine, index: np.ndarray) -> PlanExecutor:
        """A new executor for ``engine`` holding the plans and parameters of this one's games
        ``index``, in order (for an engine made of those games, e.g. after dropping the games
        that have ended)."""
        out = PlanExecutor(engine)
        for name in _GAME_FIELDS:
            setattr(out, name, getattr(self, name)[index].copy())
        return out

    def set_params(self, index: np.ndarray, params: ExecutorParams) -> None:
        """Use ``params`` for games ``index`` from now on (call before :meth:`plan`)."""
        cfg = self.engine.config
        speed = cfg.sigma_p if params.speed is None else params.speed
        if not 0 < speed <= cfg.sigma_p:
            raise ValueError(f"ExecutorParams.speed: got {speed}; allowed: (0, sigma_p]")
        hop = cfg.r_com if params.hop_range is None else params.hop_range
        if not hop > 0:
            raise ValueError(f"ExecutorParams.hop_range: got {hop}; allowed: > 0")
        self.speed[index] = speed
        self.just_in_time[index] = params.just_in_time
        self.spread_turns[index] = params.spread_turns
        self.hop_range[index] = hop

    # ------------------------------------------------------------------ planning
    def plan(self, index: np.ndarray) -> None:
        """Plan games ``index`` (int array) from their current engine state."""
        idx = np.asarray(index, dtype=np.int64)
        if idx.size == 0:
            return
        eng = self.engine
        cfg = eng.config
        hops = self.hop_range[idx]
        for hop in np.unique(hops):  # one planner call per hop range in use
            sub = idx[hops == hop]
            h = None if hop == cfg.r_com else float(hop)
            self._store(sub, plan_games(eng.pos[sub], eng.R[sub], eng.holds[sub], cfg.r_com, h))

    def assign(self, index: np.ndarray, plan: Plan) -> None:
        """Use ``plan`` (one game of it per game of ``index``, in order) for games ``index``, as
        :meth:`plan` would after planning them (e.g. one plan shared by several variants of the
        same state: it depends on the positions, R, holders and hop range only)."""
        self._store(np.asarray(index, dtype=np.int64), plan)

    def _store(self, idx: np.ndarray, p: Plan) -> None:
        eng = self.engine
        self.chain[idx] = p.chain
        self.rank[idx] = p.rank
        self.point[idx] = p.point
        self.waited[idx] = False
        self.length[idx] = p.length
        # estimate: every drone's flight to its point, then the carrying distance, 1 step / hop
        fly = np.hypot(*np.moveaxis(p.point - eng.pos[idx], -1, 0))  # (m, K)
        fly = np.where(p.rank >= 0, fly, 0.0).max(axis=1)
        est = np.ceil((fly + p.distance) / self.speed[idx]) + p.length + 1
        self.deadline[idx] = eng.t[idx] + np.ceil(1.5 * est).astype(np.int64) + REPLAN_SLACK

    # ------------------------------------------------------------------ acting
    def actions(self) -> tuple[np.ndarray, np.ndarray | None]:
        """(dp (n, K, 2), dphi (n, K) or None) for the current engine state."""
        eng = self.engine
        n, K = eng.n_envs, eng.n_agents
        late = eng.active & (eng.t >= self.deadline)
        if late.any():
            idx = np.flatnonzero(late)
            self.n_replans[idx] += 1
            self.plan(idx)
        g = np.arange(n)
        pos, rank, chain = eng.pos, self.rank, self.chain
        sp = self.speed[:, None]  # (n, 1) the critical path's step length
        rc = self.hop_range[:, None]  # (n, 1)
        in_chain = rank >= 0
        stage = np.where(eng.holds & in_chain, rank, -1).max(axis=1)  # (n,)
        pr = np.zeros((n, 2))
        pr[:, 0] = eng.R
        # next drone of every chain drone (-1: the receiver), its relay point and position
        nxt_rank = rank + 1
        has_next = in_chain & (nxt_rank < self.length[:, None])
        nxt = np.where(has_next, np.take_along_axis(chain, np.clip(nxt_rank, 0, K - 1), axis=1), -1)
        nxt_c = np.clip(nxt, 0, K - 1)
        nxt_point = np.where(has_next[..., None], self.point[g[:, None], nxt_c], pr[:, None])
        nxt_pos = np.where(has_next[..., None], pos[g[:, None], nxt_c], pr[:, None])
        st = stage[:, None]
        carrier = in_chain & (rank == st)
        waiting = in_chain & (rank > st)
        # carrier: to its target until within r_com, then on to the actual next receiver
        d_tgt = np.hypot(*np.moveaxis(nxt_point - pos, -1, 0))
        reach = rc
        arrived = d_tgt <= reach * (1 + 1e-9) + _AT
        dp_carry = np.where(
            arrived[..., None], _toward(pos, nxt_pos, 0.0, sp), _toward(pos, nxt_point, reach, sp)
        )
        # waiting drones: to the relay point; the retriever: retrieval point or the sender
        retriever = waiting & (rank == 0)
        d_pt = np.hypot(*np.moveaxis(self.point - pos, -1, 0))
        at_point = retriever & (d_pt <= _AT)
        to_sender = retriever & ((at_point & self.waited) | self._jam)
        self.waited = at_point
        goal = np.where(to_sender[..., None], 0.0, self.point)
        bound = None
        if self._dir or self.just_in_time.any():
            bound = self._handover_bounds(stage, carrier, nxt_point, d_tgt, d_pt)
        step = np.broadcast_to(sp, (n, K))
        if self.just_in_time.any():
            jit = self.just_in_time[:, None] & ~retriever
            step = np.where(jit, self._jit_step(bound, d_pt), step)
        dp_wait = _toward(pos, goal, 0.0, step)
        # a retriever that the sender already reaches where it is stays (it is served this step)
        served = retriever & self._sender_reaches(pos)
        dp_wait = np.where(served[..., None], 0.0, dp_wait)
        # a carrier whose hand-over link already holds (to where its next receiver will be after
        # its own move, with the antenna as it is now) stays: moving would only cost
        nxt_after = np.where(has_next[..., None], nxt_pos + dp_wait[g[:, None], nxt_c], nxt_pos)
        holds_link = carrier & arrived & self._link_holds(pos, nxt_after)
        dp_carry = np.where(holds_link[..., None], 0.0, dp_carry)
        dp = np.where(carrier[..., None], dp_carry, np.where(waiting[..., None], dp_wait, 0.0))
        dphi = None
        if self._dir:
            dphi = self._steer(carrier, waiting, nxt_point, nxt_pos, bound)
        return dp, dphi

    def _jit_step(self, bound: np.ndarray, d_pt: np.ndarray) -> np.ndarray:
        """(n, K) step lengths of waiting drones that arrive at their relay point just when
        their predecessor's hand-over can first happen (``bound`` of the predecessor)."""
        eng = self.engine
        K = eng.n_agents
        g = np.arange(eng.n_envs)[:, None]
        # by drone: the predecessor of drone j is chain[rank[j] - 1] (itself where rank < 1)
        pred = np.take_along_axis(self.chain, np.clip(self.rank - 1, 0, K - 1), axis=1)
        pred = np.where(self.rank >= 1, np.maximum(pred, 0), 0)
        arrive = np.maximum(bound[g, pred], 1.0)
        return np.minimum(d_pt / arrive, eng.config.sigma_p)

    def _link_holds(self, tx_pos: np.ndarray, rx_pos: np.ndarray) -> np.ndarray:
        """(n, K) bool: would a link from each drone (at ``tx_pos``, antenna as now) to
        ``rx_pos`` succeed with the jammer where it is now (the engine's link test)."""
        eng = self.engine
        cfg = eng.config
        delta = rx_pos - tx_pos
        dist2 = (delta * delta).sum(axis=-1)
        gain = directional_gain(tx_pos, eng.phi, rx_pos, cfg.n_elements) if self._dir else 1.0
        jam_dist2 = None
        if self._jam:
            dj = rx_pos - eng.jam_pos[:, None, :]
            jam_dist2 = (dj * dj).sum(axis=-1)
        return link_succeeds(gain, dist2, jam_dist2, cfg.c_jam, cfg.sinr_threshold)

    def _sender_reaches(self, rx_pos: np.ndarray) -> np.ndarray:
        """(n, K) bool: would the (isotropic) sender reach drones at ``rx_pos`` now."""
        eng = self.engine
        cfg = eng.config
        dist2 = (rx_pos * rx_pos).sum(axis=-1)
        jam_dist2 = None
        if self._jam:
            dj = rx_pos - eng.jam_pos[:, None, :]
            jam_dist2 = (dj * dj).sum(axis=-1)
        return link_succeeds(1.0, dist2, jam_dist2, cfg.c_jam, cfg.sinr_threshold)

    def _handover_bounds(
        self,
        stage: np.ndarray,
        carrier: np.ndarray,
        nxt_point: np.ndarray,
        d_tgt: np.ndarray,
        d_pt: np.ndarray,
    ) -> np.ndarray:
        """(n, K) lower bound L on the steps until each chain drone's hand-over, along the chain
        (the retriever's flight, then per drone its carrying distance, one step per hand-over at
        least; the carrier's own flight to within range of its target)."""
        eng = self.engine
        n, K = eng.n_envs, eng.n_agents
        sp, rc = self.speed, self.hop_range[:, None]
        g = np.arange(n)
        carry = np.maximum(0.0, np.hypot(*np.moveaxis(nxt_point - self.point, -1, 0)) - rc)
        own = np.maximum(1.0, np.ceil(carry / sp[:, None] - 1e-9))  # (n, K) by drone
        bound = np.zeros((n, K))
        acc = np.zeros(n)
        for r in range(K):
            j = self.chain[:, r]
            on = j >= 0
            jc = np.clip(j, 0, K - 1)
            if r == 0:
                first = np.where(
                    stage >= 0, 0.0, np.ceil(d_pt[g, jc] / sp - 1e-9)
                )  # retriever still flying to its retrieval point
                acc = first
            is_carrier = carrier[g, jc]
            here = np.where(
                is_carrier,
                np.maximum(1.0, np.ceil(np.maximum(0.0, d_tgt[g, jc] - rc[:, 0]) / sp - 1e-9)),
                acc + own[g, jc],
            )
            acc = np.where(on & (r >= np.maximum(stage, 0)), here, acc)
            bound[g[on], jc[on]] = acc[on]
        return bound

    def _steer(
        self,
        carrier: np.ndarray,
        waiting: np.ndarray,
        nxt_point: np.ndarray,
        nxt_pos: np.ndarray,
        bound: np.ndarray,
    ) -> np.ndarray:
        """Antenna turns (n, K) of the chain drones that still have to transmit: deferred, or
        spread evenly over the ``bound`` steps left (``spread_turns``)."""
        eng = self.engine
        cfg = eng.config
        rc, sphi = self.hop_range[:, None], cfg.sigma_phi
        pos = eng.pos
        # aim: carrier at the actual next receiver; waiting drones from their relay point
        aim_from = np.where(carrier[..., None], pos, self.point)
        aim_to = np.where(carrier[..., None], nxt_pos, nxt_point)
        delta = aim_to - aim_from
        want = np.arctan2(delta[..., 1], delta[..., 0])
        turn = wrap_angle(want - eng.phi)
        # where the hand-over should happen: R_com short of the next receiver along the aim
        gap = np.hypot(delta[..., 0], delta[..., 1])
        ahead = np.where(gap > rc, (gap - rc) / np.where(gap > 0, gap, 1.0), 0.0)
        hand_pos = aim_from + delta * ahead[..., None]
        turn = np.where(self._link_holds(hand_pos, aim_to), 0.0, turn)  # aligned enough already
        amount = np.clip(np.abs(turn) - (bound - 1.0) * sphi, 0.0, sphi)
        if self.spread_turns.any():
            even = np.abs(turn) / np.maximum(bound, 1.0)
            amount = np.where(self.spread_turns[:, None], np.minimum(even, sphi), amount)
        amount = np.minimum(amount, np.abs(turn))
        active = carrier | waiting
        return np.where(active, np.sign(turn) * amount, 0.0)
