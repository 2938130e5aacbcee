"""The aids' episode counts over a checkpoint (relay_gym.training.aids, the lifecycle): each
training game's finished episodes are saved with every checkpoint and a resume continues them,
so the aids counted in episodes (``aids.bonus.episodes``, ``aids.curriculum.episodes``) are not
paid again; their state is logged as ``train/shaping_on`` / ``train/curriculum_progress`` in
every framework. Counts are worked out by hand: an adapter whose games restart on a fixed plan,
and real runs at C_time = 0.01, where T_max = 1 and every episode ends after one step (each
game finishes one episode per step it plays)."""

from __future__ import annotations

import json
import signal
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("tensorboard")

from relay_gym.core.config import RelayConfig  # noqa: E402
from relay_gym.core.initial_states import sample_initial_states  # noqa: E402
from relay_gym.models.formats import meta_path  # noqa: E402
from relay_gym.training.aids import (  # noqa: E402
    AidedEngine,
    Curriculum,
    ExchangeBonus,
    TrainingAids,
    aid_state,
)
from relay_gym.training.monitor import RunMonitor  # noqa: E402
from relay_gym.training.run import RunFolder  # noqa: E402
from tests.conftest import read_scalars  # noqa: E402
from tests.training.test_training_lifecycle import BaselineAdapter, _run, _settings  # noqa: E402

CONFIG = RelayConfig(n_agents=2)
#: C_time at which T_max = ceil(0.01 x 45) = 1 step at K = 2 (SPEC.md's horizon; 38.5 and 51.5
#: at K = 1 and 3 give 1 too).
ONE_STEP = "horizon_factor=0.01"


def _meta_counts(model: Path) -> dict[str, list[int]]:
    """The episode counts in the metadata of the checkpoint's model ``model``."""
    return json.loads(meta_path(model).read_text())["extra"]["aid_episodes"]


# ---------------------------------------------------------------------- the engine
def test_engine_counts_finished_episodes_and_resumes_them() -> None:
    rng = np.random.default_rng(0)
    eng = AidedEngine(CONFIG, 3, TrainingAids(bonus=ExchangeBonus(share=None, episodes=2)))
    assert eng.episodes_done().tolist() == [0, 0, 0]  # never started
    eng.reset(sample_initial_states(CONFIG, 3, rng))  # episode 0 of every game
    eng.reset(sample_initial_states(CONFIG, 1, rng), [1])  # game 1: episode 0 over, 1 starts
    assert eng.episodes_done().tolist() == [0, 1, 0]
    eng.w[2] = 1  # game 2 delivered; its reset not yet done: its episode counts as finished
    assert eng.episodes_done().tolist() == [0, 1, 1]
    fresh = AidedEngine(CONFIG, 3, eng.aids)
    fresh.resume_episodes(np.array([5, 1, 0]))
    assert fresh.episodes_done().tolist() == [5, 1, 0]  # what the checkpoint said
    fresh.reset(sample_initial_states(CONFIG, 3, rng))  # the next episodes: numbers 5, 1, 0
    assert fresh.episode_number.tolist() == [5, 1, 0]
    assert fresh.aid_shares()["shaping_on"] == pytest.approx(2 / 3)  # 5 >= 2: game 0 unpaid
    with pytest.raises(ValueError, match="3 games"):
        fresh.resume_episodes(np.array([1, 2]))
    with pytest.raises(ValueError, match="integer >= 0"):
        fresh.resume_episodes(np.array([1, -1, 0]))


def test_aid_state_is_the_monitors_and_covers_episode_windows(tmp_path) -> None:
    # one formula for the engine and the run's scalars; share windows as before
    share = TrainingAids(bonus=ExchangeBonus(share=0.4), curriculum=Curriculum(share=0.5))
    assert aid_state(share, 0.2) == {"shaping_on": 1.0, "curriculum_progress": 0.4}
    assert aid_state(share, 0.6) == {"shaping_on": 0.0, "curriculum_progress": 1.0}
    # windows of 4 episodes: games at episodes 0, 2, 4, 6 -> bonus paid in 2 of 4; widening
    # done min(e / 4, 1) = 0, 0.5, 1, 1 -> mean 0.625
    episodes = TrainingAids(bonus=ExchangeBonus(share=None, episodes=4),
                            curriculum=Curriculum(share=None, episodes=4))  # fmt: skip
    e = np.array([0, 2, 4, 6])
    assert aid_state(episodes, 0.9, e) == {"shaping_on": 0.5, "curriculum_progress": 0.625}
    assert aid_state(episodes, 0.9) == {}  # no games known: no value
    assert aid_state(TrainingAids(), 0.3) == {"shaping_on": 0.0, "curriculum_progress": 1.0}
    run = RunFolder(tmp_path / "run")
    settings = _settings(steps=100, aids=episodes.as_dict())
    m = RunMonitor(run, settings)
    scalars = m.aid_scalars(50, {"K1": e[:2], "K2": e[2:]})  # batches taken together
    assert scalars == {"train/shaping_on": 0.5, "train/curriculum_progress": 0.625}


# ---------------------------------------------------------------------- the lifecycle
class EpisodeAdapter(BaselineAdapter):
    """The baseline adapter with three aided games of K = 2: ``learn`` starts them (as SB3's
    first reset does), then every iteration ends each game's episode and starts the next, and
    game 0's twice: after i iterations the games play episodes 2i, i, i (that many finished)."""

    def __init__(self, aids: TrainingAids, stop_at: int | None = None) -> None:
        super().__init__(stop_at)
        self.engine = AidedEngine(CONFIG, 3, aids, seed=0)
        self.rng = np.random.default_rng(0)
        self.at_start: list[int] = []

    def _restart(self, games: list[int]) -> None:
        self.engine.reset(sample_initial_states(CONFIG, len(games), self.rng), games)

    def learn(self, lifecycle: Any) -> None:
        self.at_start = self.engine.episodes_done().tolist()  # before the first reset
        self._restart([0, 1, 2])
        while self.steps < lifecycle.settings.steps:
            self._restart([0, 1, 2])
            self._restart([0])
            self.steps += 10
            if self.steps == self.stop_at:
                lifecycle.stop.signal = signal.SIGINT
            if not lifecycle.after_iteration(self.steps):
                return

    def aid_episodes(self) -> dict[str, Any]:
        return {"games": self.engine.episodes_done()}

    def resume_aid_episodes(self, counts: dict[str, Any]) -> None:
        self.engine.resume_episodes(counts["games"])


BONUS_5 = TrainingAids(bonus=ExchangeBonus(share=None, episodes=5))


def test_resume_continues_the_counts_and_does_not_pay_the_bonus_again(tmp_path, capsys) -> None:
    settings = _settings(aids=BONUS_5.as_dict())  # 4 iterations of 10; checkpoints at 20, 30
    first = EpisodeAdapter(BONUS_5, stop_at=20)
    code, run = _run(tmp_path, settings, first)
    assert code == 130 and first.saved == [20]
    # 2 iterations: games at episodes 4, 2, 2, none of them finished
    assert _meta_counts(run.checkpoint_path(20, ".pt")) == {"games": [4, 2, 2]}
    second = EpisodeAdapter(BONUS_5)
    assert _run(tmp_path, settings, second, resume=True)[0] == 0
    assert second.at_start == [4, 2, 2]  # the counts at the checkpoint
    assert second.engine.episode_number.tolist() == [8, 4, 4]  # as an uninterrupted run's
    assert _meta_counts(run.checkpoint_path(30, ".pt")) == {"games": [6, 3, 3]}
    assert _meta_counts(run.checkpoint_path(40, ".pt")) == {"games": [8, 4, 4]}
    assert "warning" not in capsys.readouterr().err
    # the bonus (first 5 episodes of each game) over the iterations' ends: episodes (2, 1, 1),
    # (4, 2, 2) all paid; (6, 3, 3), (8, 4, 4) game 0 no longer (a restart of the counts would
    # pay all three again)
    shaping = read_scalars(run.path)["train/shaping_on"]
    assert [s for s, _ in shaping] == [10, 20, 30, 40]
    assert [v for _, v in shaping] == pytest.approx([1.0, 1.0, 2 / 3, 2 / 3])
    assert "train/curriculum_progress" in read_scalars(run.path)  # off: 1 throughout
    assert "aid_episodes" not in json.loads(
        (run.path / "final_model.meta.json").read_text())["extra"]  # fmt: skip


def test_checkpoint_without_counts_resumes_with_one_warning(tmp_path, capsys) -> None:
    settings = _settings(aids=BONUS_5.as_dict())
    _, run = _run(tmp_path, settings, EpisodeAdapter(BONUS_5, stop_at=20))
    meta = meta_path(run.checkpoint_path(20, ".pt"))
    doc = json.loads(meta.read_text())
    del doc["extra"]["aid_episodes"]  # as written before the counts were kept
    meta.write_text(json.dumps(doc))
    capsys.readouterr()
    second = EpisodeAdapter(BONUS_5)
    assert _run(tmp_path, settings, second, resume=True)[0] == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and "no episode counts" in warnings[0]
    assert second.at_start == [0, 0, 0]  # said, not silent: the counts start again


def test_share_windows_need_no_counts(tmp_path, capsys) -> None:
    aids = TrainingAids(bonus=ExchangeBonus(share=0.5))
    settings = _settings(aids=aids.as_dict())
    _, run = _run(tmp_path, settings, EpisodeAdapter(aids, stop_at=20))
    meta = meta_path(run.checkpoint_path(20, ".pt"))
    doc = json.loads(meta.read_text())
    del doc["extra"]["aid_episodes"]
    meta.write_text(json.dumps(doc))
    capsys.readouterr()
    assert _run(tmp_path, settings, EpisodeAdapter(aids), resume=True)[0] == 0
    assert "warning" not in capsys.readouterr().err


# ---------------------------------------------------------------------- the frameworks
def _counts(run: Path, steps: int, suffix: str) -> dict[str, list[int]]:
    return _meta_counts(run / "checkpoints" / f"step_{steps:012d}{suffix}")


def test_sb3_checkpoints_and_resumes_the_counts(tmp_path, relay_train, sb3_tiny) -> None:
    pytest.importorskip("stable_baselines3")
    run = tmp_path / "run"
    # 4 games, rollouts of 16 steps (64 game steps); every step ends every game's episode
    argv = ["--algo", "ppo", "--agents", "2", "--out", str(run)]
    bonus = "aids.bonus={share: null, episodes: 40}"
    assert relay_train(*argv, "--steps", "256", "--set", *sb3_tiny, ONE_STEP, bonus) == 0
    assert _counts(run, 256, ".zip") == {"games": [64] * 4}  # 256 / 4 steps per game
    assert relay_train(*argv, "--steps", "512", "--resume") == 0
    assert _counts(run, 512, ".zip") == {"games": [128] * 4}
    # paid while a game's episodes < 40: at 64 and 128 game steps (16, 32 each), not from 192
    # (48) on, nor after the resume (a restart of the counts would pay at 320 and 384)
    shaping = read_scalars(run)["train/shaping_on"]
    assert shaping == [(g, float(g // 4 < 40)) for g in range(64, 512 + 1, 64)]


def test_set_trainer_counts_per_k_across_stages_and_resume(tmp_path, relay_train) -> None:
    from tests.training.test_set_train import TINY

    run = tmp_path / "run"
    # stages of one iteration (4 games x 4 steps) cycling K = 1, 2: each game of a stage's K
    # finishes 4 episodes per stage
    argv = ["--algo", "set-mappo", "--agents", "1", "2", "--out", str(run)]
    bonus = "aids.bonus={share: null, episodes: 6}"
    assert relay_train(*argv, "--steps", "32", *TINY, ONE_STEP, bonus) == 0
    assert _counts(run, 32, ".set.pt") == {"K1": [4] * 4, "K2": [4] * 4}
    assert relay_train("--algo", "set-mappo", "--steps", "64", "--out", str(run), "--resume") == 0
    # stages 2 (K = 1) and 3 (K = 2) go on counting from K's last stage: 8 each
    assert _counts(run, 48, ".set.pt") == {"K1": [8] * 4, "K2": [4] * 4}
    assert _counts(run, 64, ".set.pt") == {"K1": [8] * 4, "K2": [8] * 4}
    # the share of the 4 or 8 games whose bonus (episodes < 6) is paid
    shaping = read_scalars(run)["train/shaping_on"]
    assert shaping == [(16, 1.0), (32, 1.0), (48, 0.5), (64, 0.0)]


def test_mappo_checkpoints_and_resumes_the_counts(tmp_path, relay_train, marl_tiny) -> None:
    pytest.importorskip("benchmarl")
    run = tmp_path / "run"
    # 10 games, batches of 400 frames: 40 steps, so 40 episodes, of each game per batch
    argv = ["--algo", "mappo", "--defaults", "base", "--agents", "2", "--out", str(run)]
    aids = ["aids.bonus={share: null, episodes: 60}",
            "aids.curriculum={share: null, episodes: 160}"]  # fmt: skip
    assert relay_train(*argv, "--steps", "400", "--set", *marl_tiny, ONE_STEP, *aids) == 0
    assert _counts(run, 400, ".pt") == {"games": [40] * 10}
    assert relay_train("--algo", "mappo", "--steps", "800", "--out", str(run), "--resume") == 0
    assert _counts(run, 800, ".pt") == {"games": [80] * 10}
    tags = read_scalars(run)
    # 40 < 60 paid, 80 not (a restart of the counts would pay at 800 again); widening done
    # 40 / 160 and 80 / 160
    assert tags["train/shaping_on"] == [(400, 1.0), (800, 0.0)]
    assert tags["train/curriculum_progress"] == [(400, 0.25), (800, 0.5)]
