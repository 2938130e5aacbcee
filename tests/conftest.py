"""Test-wide settings and the fixtures the training tests share (tiny runs, configs, engines)."""

from __future__ import annotations

import glob
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest


@pytest.fixture(autouse=True, scope="session")
def _sb3_logs_in_pytest_tmp(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """SB3 makes a log folder for every learn() call; keep them in pytest's temporary folder."""
    mp = pytest.MonkeyPatch()
    mp.setenv("SB3_LOGDIR", str(tmp_path_factory.mktemp("sb3_logs")))
    yield
    mp.undo()


# ------------------------------------------------------------------------------ configs
#: --set values of a tiny SB3 run: 4 games, 16-unit networks, evaluation and checkpoints every
#: 200 game steps on 8 held-out states, no warm start (the defaults table's PPO / A2C entries
#: warm-start from the planner: tests/training/test_warm_start.py covers it).
SB3_TINY = ["eval.every=200", "eval.n_states=8", "checkpoint_every=200", "n_games=4",
            "hyperparams.policy_kwargs.net_arch=[16,16]", "warm_start=null"]  # fmt: skip
ON_POLICY_TINY = ["hyperparams.n_steps=16", "hyperparams.batch_size=64"]
OFF_POLICY_TINY = ["hyperparams.learning_starts=50", "hyperparams.buffer_size=2000",
                   "hyperparams.batch_size=32"]  # fmt: skip
#: A tiny BenchMARL run: iterations of 400 frames (10 games x 40 steps), 16-unit networks,
#: 10 held-out states, evaluation and checkpoints every 400 frames.
MARL_TINY = ["hyperparams.frames_per_batch=400", "n_games=10", "eval.n_states=10",
             "eval.every=400", "checkpoint_every=400",
             "hyperparams.model.num_cells=[16,16]"]  # fmt: skip
MARL_OFF_POLICY = ["hyperparams.experiment.off_policy_n_optimizer_steps=3",
                   "hyperparams.experiment.off_policy_train_batch_size=64"]  # fmt: skip


@pytest.fixture
def sb3_tiny() -> list[str]:
    """``--set`` values of a tiny PPO run (:data:`SB3_TINY` and :data:`ON_POLICY_TINY`)."""
    return [*SB3_TINY, *ON_POLICY_TINY]


@pytest.fixture
def marl_tiny() -> list[str]:
    """``--set`` values of a tiny BenchMARL run (:data:`MARL_TINY`)."""
    return list(MARL_TINY)


@pytest.fixture
def relay_train() -> Callable[..., int]:
    """``relay_train(*argv)``: relay-train's main with ``--no-progress``; returns its exit
    status (a usage error's ``SystemExit`` code is returned too)."""
    from relay_gym.training.cli import main

    def run(*argv: str) -> int:
        try:
            return main([*map(str, argv), "--no-progress"])
        except SystemExit as exc:
            return int(exc.code or 0)

    return run


@pytest.fixture
def small_config():  # noqa: ANN201 - a RelayConfig
    """The iso game with K = 2 drones at the training horizon C_time = 1."""
    from relay_gym.core.config import RelayConfig

    return RelayConfig(n_agents=2, horizon_factor=1.0)


@pytest.fixture
def make_engine(small_config) -> Callable[..., object]:  # noqa: ANN001
    """``make_engine(n, config=None, seed=0)``: a RelayEngine of ``n`` games reset on sampled
    initial states."""
    from relay_gym.core.engine import RelayEngine
    from relay_gym.core.initial_states import sample_initial_states

    def make(n: int, config=None, seed: int = 0):  # noqa: ANN001, ANN202
        cfg = config or small_config
        engine = RelayEngine(cfg, n)
        engine.reset(sample_initial_states(cfg, n, np.random.default_rng(seed)))
        return engine

    return make


def read_scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    """Every TensorBoard scalar under ``run/tb`` (all event files, sub-folders too) as
    (step, value) in the order they were written."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    timed: dict[str, list[tuple[float, int, float]]] = {}
    files = sorted(glob.glob(str(run / "tb" / "**" / "events.out.tfevents.*"), recursive=True))
    for f in files:
        ea = EventAccumulator(f, size_guidance={"scalars": 0})
        ea.Reload()
        for tag in ea.Tags()["scalars"]:
            timed.setdefault(tag, []).extend((e.wall_time, e.step, e.value)
                                             for e in ea.Scalars(tag))  # fmt: skip
    return {tag: [(s, v) for _, s, v in sorted(ev)] for tag, ev in timed.items()}


@pytest.fixture
def scalars() -> Callable[[Path], dict[str, list[tuple[int, float]]]]:
    """:func:`read_scalars` (reads each event file on its own: no reader-side purge)."""
    return read_scalars
