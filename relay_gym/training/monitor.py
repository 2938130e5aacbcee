"""The bookkeeping of a relay-train run: its status, the best evaluation, the checkpoint and
evaluation cadences, the aids' scalars and the exit codes.

The run lifecycle (:mod:`relay_gym.training.lifecycle`) makes one :class:`RunMonitor` per run,
tells it the game steps done (:meth:`RunMonitor.checkpoint_due`, :meth:`RunMonitor.eval_due`),
hands it each held-out evaluation (:meth:`RunMonitor.record_eval`: true when the model is the
best so far, to be saved as ``best_model``), logs :meth:`RunMonitor.aid_scalars`, and ends with
:meth:`RunMonitor.finished` or :meth:`RunMonitor.interrupted`, which write ``status.json`` and
return the exit code.

Exit codes of relay-train: :data:`EXIT_OK` (0, finished, or nothing to do),
:data:`EXIT_FAILED` (1, an error while training: ``status.json`` says ``failed`` and the
newest checkpoint resumes it), :data:`EXIT_USAGE` (2, refused before anything was written:
bad options or settings, a refused resume, a locked or unusable folder),
:data:`EXIT_INTERRUPTED` (130, SIGINT / SIGTERM / SIGHUP).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from relay_gym.training.aids import aid_state
from relay_gym.training.run import RunFolder
from relay_gym.training.settings import RunSettings

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


def next_multiple(done: int, every: int) -> int:
    """The first multiple of ``every`` strictly after ``done``."""
    return (done // every + 1) * every


class RunMonitor:
    """Status, best V, cadences and aid scalars of one run (module docstring).

    Args:
        run: the run folder (locked by the caller).
        settings: the run's settings.
        start: game steps already done (the resumed checkpoint's, or 0).
    """

    def __init__(self, run: RunFolder, settings: RunSettings, start: int = 0,
                 extra_status: Callable[[], dict[str, Any]] | None = None) -> None:  # fmt: skip
        self.run = run
        self._extra_status = extra_status
        self.settings = settings
        self.total = settings.steps
        self.t0 = time.time()
        status = run.status() if start > 0 else {}
        best, score = status.get("best_eval_V"), status.get("best_eval_score")
        self.best_v: float | None = float(best) if isinstance(best, (int, float)) else None
        #: The best evaluation's score when a trainer judges "best" by its own score
        #: (:meth:`record_eval`'s ``score``), else None; kept in status.json as best_eval_score.
        self.best_score: float | None = float(score) if isinstance(score, (int, float)) else None
        #: The best evaluation's tier (:meth:`record_eval`); a trainer that uses tiers restores
        #: it from its own checkpoint.
        self.best_tier = 0
        self.game_steps = int(start)
        self.next_checkpoint = next_multiple(start, settings.checkpoint_every)
        self.next_eval = next_multiple(start, settings.eval.every)

    # ---------------------------------------------------------------- progress and aids
    def progress(self, game_steps: int | None = None) -> float:
        """Training progress in [0, 1] (what the aids' schedules follow)."""
        g = self.game_steps if game_steps is None else game_steps
        return min(max(g / self.total, 0.0), 1.0)

    def aid_scalars(
        self, game_steps: int | None = None, episodes: Mapping[str, Any] | None = None
    ) -> dict[str, float]:
        """``train/shaping_on`` (the share of the training games whose exchange bonus is paid:
        1 or 0 for a window in shares of ``--steps``) and ``train/curriculum_progress`` (the
        mean share of the curriculum's widening done; 1 when it is off or over) at
        ``game_steps``, over the games whose current episodes are ``episodes`` (the trainer's
        counts by batch of games, all batches together; :func:`relay_gym.training.aids.
        aid_state`); an aid counted in episodes is left out when there are none."""
        games = np.concatenate([np.ravel(v) for v in episodes.values()]) if episodes else None
        state = aid_state(self.settings.aids, self.progress(game_steps), games)
        return {f"train/{name}": value for name, value in state.items()}

    # ---------------------------------------------------------------- cadences
    def advance(self, game_steps: int) -> None:
        """Record the game steps done."""
        self.game_steps = max(self.game_steps, int(game_steps))

    def checkpoint_due(self, game_steps: int) -> bool:
        """Whether a checkpoint is due at ``game_steps`` (then call :meth:`checkpoint_done`)."""
        return game_steps >= self.next_checkpoint

    def checkpoint_done(self, game_steps: int) -> None:
        """A checkpoint was written at ``game_steps``: status ``running`` at that count."""
        self.next_checkpoint = next_multiple(game_steps, self.settings.checkpoint_every)
        self.set_running(game_steps)

    def eval_due(self, game_steps: int) -> bool:
        """Whether a held-out evaluation is due (never when ``eval.n_states`` is 0)."""
        return self.settings.eval.n_states > 0 and game_steps >= self.next_eval

    def record_eval(
        self, game_steps: int, v_mean: float, score: float | None = None, tier: int = 0
    ) -> bool:
        """Note an evaluation's mean V; true when it is the best so far (save best_model).

        "Best" is the highest mean V, or with ``score`` the highest score (a trainer's own
        criterion, e.g. the set trainer's mean V / baseline V over several K); best_eval_V is
        then the mean V of the best-scored evaluation. An evaluation of a higher ``tier`` beats
        every one of a lower tier whatever their scores (the set trainer's success floor)."""
        self.next_eval = next_multiple(game_steps, self.settings.eval.every)
        judged = v_mean if score is None else score
        if not math.isfinite(judged):
            return False
        best = self.best_v if score is None else self.best_score
        if best is None or (tier, judged) > (self.best_tier, best):
            self.best_v = float(v_mean)
            if score is not None:
                self.best_score = float(score)
            self.best_tier = int(tier)
            return True
        return False

    # ---------------------------------------------------------------- status
    def extra(self) -> dict[str, Any]:
        """What every saved model of the run records in its metadata's ``extra``."""
        return {"game_steps": int(self.game_steps), "seed": self.settings.seed,
                "algo": self.settings.algo, "run_dir": str(self.run.path),
                "wall_s": round(time.time() - self.t0, 1)}  # fmt: skip

    def status_extra(self) -> dict[str, Any]:
        """Keys a trainer adds to every status.json it writes (``extra_status``'s)."""
        return {} if self._extra_status is None else self._extra_status()

    def _status(self, state: str, game_steps: int, **extra: Any) -> None:
        if self.best_score is not None:
            extra = {"best_eval_score": self.best_score, **extra}
        extra = {**self.status_extra(), **extra}
        self.run.set_status(state, game_steps, best_eval_V=self.best_v, **extra)

    def set_running(self, game_steps: int) -> None:
        self.advance(game_steps)
        self._status("running", game_steps)

    def finished(self, game_steps: int, message: str) -> int:
        """Status ``finished``; prints ``message``; returns :data:`EXIT_OK`."""
        self.advance(game_steps)
        self._status("finished", game_steps)
        _say(message)
        return EXIT_OK

    def interrupted(self, game_steps: int) -> int:
        """Status ``interrupted`` at the checkpoint's ``game_steps``; returns 130."""
        self._status("interrupted", game_steps)
        _say(f"interrupted at {game_steps:,} game steps; continue with --resume")
        return EXIT_INTERRUPTED


def _say(message: str) -> None:
    import sys

    print(f"relay-train: {message}", file=sys.stderr)
