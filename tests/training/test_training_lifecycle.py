"""The run lifecycle (relay_gym.training.lifecycle) on a framework-free adapter whose policy is
the baseline: the rounding of --steps, the evaluation and checkpoint cadences, the warm start's
step-0 evaluation and record, a stop's checkpoint and a resume that trains exactly the
remaining game steps, the device setting. Counts are worked out by hand from the settings."""

from __future__ import annotations

import json
import signal
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

pytest.importorskip("tensorboard")

from relay_gym.evaluation.policies import make_policy  # noqa: E402
from relay_gym.training.lifecycle import Lifecycle, run_device  # noqa: E402
from relay_gym.training.run import RunFolder  # noqa: E402
from relay_gym.training.settings import RunSettings  # noqa: E402
from tests.conftest import read_scalars  # noqa: E402


class BaselineAdapter:
    """Iterations of 10 game steps; the model is the baseline; files are JSON."""

    model_suffix = ".pt"

    def __init__(self, stop_at: int | None = None) -> None:
        self.steps, self.stop_at, self.saved, self.imitated = 0, stop_at, [], 0
        self.lifecycle: Any = None

    def state_files(self, run: RunFolder) -> list[tuple[int, Path]]:
        return run.checkpoint_files("checkpoint", ".pt")

    def load_state(self, path: Path) -> int:
        self.steps = json.loads(path.read_text())["steps"]
        return self.steps

    def build(self, lifecycle: Any) -> None:
        self.lifecycle = lifecycle

    def iteration_steps(self) -> int:
        return 10

    def warm_start(self, ws: Any, seed: int) -> tuple[int, list[dict[str, float]]]:
        self.imitated += 1
        return 7, [{"actor": 1.0}, {"actor": 0.5}]

    def learn(self, lifecycle: Any) -> None:
        while self.steps < lifecycle.settings.steps:
            self.steps += 10
            if self.steps == self.stop_at:
                lifecycle.stop.signal = signal.SIGINT  # what the first SIGINT sets
            if not lifecycle.after_iteration(self.steps):
                return

    def game_steps(self) -> int:
        return self.steps

    def save_state(self, run: RunFolder, game_steps: int, extra: dict[str, Any]) -> None:
        (run.checkpoints / f"checkpoint_{game_steps:012d}.pt").write_text(
            json.dumps({"steps": game_steps})
        )
        self.export(run.checkpoint_path(game_steps, ".pt"), extra)
        self.saved.append(game_steps)

    def eval_agents(self) -> tuple[list[int], list[int]]:
        return [2], []

    def policy(self, config: Any) -> Any:
        return make_policy("baseline", config, 0)

    def export(self, path: Path, extra: dict[str, Any]) -> Path:
        path.write_text("model")
        path.with_name(path.name[: -len(".pt")] + ".meta.json").write_text(
            json.dumps({"extra": extra})
        )
        return path

    def status_extra(self) -> dict[str, Any]:
        return {"mine": 1}


def _settings(**extra: Any) -> RunSettings:
    doc = {"algo": "ppo", "agents": 2, "steps": 35, "checkpoint_every": 15,
           "eval": {"every": 20, "n_states": 4, "seed": 3}, **extra}  # fmt: skip
    return RunSettings.from_dict(doc)


def _run(tmp_path: Path, settings: RunSettings, adapter: BaselineAdapter, resume: bool = False
         ) -> tuple[int, RunFolder]:  # fmt: skip
    run = RunFolder(tmp_path / "run")
    run.prepare_dirs()
    if not resume:
        # as relay-train writes it (framework: an SB3 run, for the old-unit tests below)
        run.write_config({"settings": settings.to_dict(), "framework": "sb3",
                          "tb_steps_per_game_step": 2})  # fmt: skip
    code = Lifecycle(adapter, settings, run, resume=resume, progress_bar=False).execute()
    return code, run


def test_cadences_rounding_status_and_one_writer_in_game_steps(tmp_path, capsys) -> None:
    adapter = BaselineAdapter()
    code, run = _run(tmp_path, _settings(), adapter)
    assert code == 0
    # --steps 35 in iterations of 10: 40, said at the start
    assert (
        "--steps 35 is trained as 40 game steps (whole iterations of 10" in capsys.readouterr().err
    )
    # checkpoints due at >= 15 (written at 20, next due 30), at 30 (next 45), and the last step
    assert adapter.saved == [20, 30, 40]
    status = run.status()
    assert (status["state"], status["game_steps"], status["mine"]) == ("finished", 40, 1)
    assert status["warm_start"] is None and status["elapsed_s"] >= 0.0
    tags = read_scalars(run.path)
    # evaluations due at >= 20 (at 20, next 40) and at 40: the baseline against itself
    assert tags["eval/V_over_baseline"] == [(20, pytest.approx(1.0)), (40, pytest.approx(1.0))]
    assert [s for s, _ in tags["time/fps"]] == [10, 20, 30, 40]
    # a new run's TensorBoard counts game steps, whatever config.yaml said before
    assert run.read_config()["tb_steps_per_game_step"] == 1
    best = json.loads((run.path / "best_model.meta.json").read_text())["extra"]
    assert best["game_steps"] == 20 and best["eval"]["V_over_baseline"] == pytest.approx(1.0)


def test_a_warm_start_is_evaluated_at_step_0_and_recorded(tmp_path, capsys) -> None:
    adapter = BaselineAdapter()
    ws = {"expert": "planner", "n_states": 5, "epochs": 2}
    code, run = _run(tmp_path, _settings(warm_start=ws), adapter)
    assert code == 0 and adapter.imitated == 1
    assert "warm start on 7 planner rows (5 states, 2 epochs)" in capsys.readouterr().err
    assert adapter.saved == [0, 20, 30, 40]  # its own checkpoint at game step 0
    record = run.status()["warm_start"]
    assert (record["expert"], record["n_states"], record["epochs"]) == ("planner", 5, 2)
    assert record["step_0"]["V_over_baseline"] == pytest.approx(1.0)
    assert run.read_config()["warm_start"] == record
    final = json.loads((run.path / "final_model.meta.json").read_text())["extra"]
    assert final["warm_start"] == record
    tags = read_scalars(run.path)
    assert [s for s, _ in tags["eval/V_mean"]] == [0, 20, 40]
    assert tags["warm_start/actor_loss"] == [(0, 1.0), (1, 0.5)]  # per epoch


def test_a_stop_checkpoints_and_the_resume_trains_exactly_the_rest(tmp_path) -> None:
    settings = _settings(steps=60)
    code, run = _run(tmp_path, settings, BaselineAdapter(stop_at=20))
    assert code == 130
    assert (run.status()["state"], run.status()["game_steps"]) == ("interrupted", 20)
    assert not (run.path / "final_model.pt").exists()
    resumed = BaselineAdapter()
    code, run = _run(tmp_path, settings, resumed, resume=True)
    assert code == 0 and resumed.imitated == 0
    # from 20: checkpoints due at >= 30 (30, next 45: 50) and the last step 60
    assert resumed.saved == [30, 50, 60]
    assert (run.status()["state"], run.status()["game_steps"]) == ("finished", 60)
    # one TensorBoard run in game steps, continued: every iteration's end logged once
    assert [s for s, _ in read_scalars(run.path)["time/fps"]] == [10, 20, 30, 40, 50, 60]


@pytest.mark.parametrize(("recorded", "scale"), [(None, 2), (3, 3)])
def test_a_folder_logged_in_drone_slots_resumes_in_its_unit(tmp_path, recorded, scale) -> None:
    """A folder written when SB3 logged drone-slot steps: config.yaml without
    ``tb_steps_per_game_step`` (PPO on the slot view at K = 2: 2 TensorBoard steps per game
    step) or with it (3, as recorded) goes on logging in that unit."""
    settings = _settings(steps=40)
    code, run = _run(tmp_path, settings, BaselineAdapter(stop_at=20))
    assert code == 130
    doc = {k: v for k, v in run.read_config().items() if k != "tb_steps_per_game_step"}
    run.write_config(doc if recorded is None else {**doc, "tb_steps_per_game_step": recorded})
    code, run = _run(tmp_path, settings, BaselineAdapter(), resume=True)
    assert code == 0
    # iterations end at 10, 20 (the new run's game steps), then 30, 40 in the old unit
    assert [s for s, _ in read_scalars(run.path)["time/fps"]] == [10, 20, 30 * scale, 40 * scale]


def test_the_device_setting_is_read_in_one_place() -> None:
    import torch

    gpu = torch.cuda.is_available() and torch.cuda.device_count() > 0
    assert run_device(_settings()) == ("cuda:0" if gpu else "cpu")  # none given: auto
    assert run_device(_settings(device="cpu")) == "cpu"
    assert run_device(SimpleNamespace(device=None)) == "cpu"
    assert run_device(SimpleNamespace(device="cuda:1")) == "cuda:1"  # resolved by relay-train
