"""relay_gym.evaluation.model_formats and run_models: one registry of model formats; which file
plays a relay-train run folder (final, else best, else the newest checkpoint with metadata),
said in one line; relay-eval plays an interrupted run folder (issue 17, item 5)."""

from __future__ import annotations

import csv
import json

import pytest

from relay_gym.evaluation import model_formats, run_models
from relay_gym.evaluation.entry_points import policy_kind


def _touch(path, meta: bool = True) -> None:  # noqa: ANN001
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"model")
    if meta:
        run_models.meta_file(path).write_text("{}")


def test_unfinished_run_folders_play_their_best_model_then_their_newest_checkpoint(
    tmp_path, capsys, monkeypatch
) -> None:
    monkeypatch.setattr(run_models, "_ANNOUNCED", set())
    run = tmp_path / "run"
    ck = run / "checkpoints"
    _touch(ck / "step_000000000200.zip")
    _touch(ck / "step_000000001000.zip")
    _touch(ck / "step_000000002000.zip", meta=False)  # no metadata: not playable
    (ck / "step_000000003000.partial.zip").write_bytes(b"half")  # a save cut off
    (run / "status.json").write_text(json.dumps({"state": "interrupted", "game_steps": 2000}))
    found = model_formats.find_model(run)
    assert found is not None and found.path == ck / "step_000000001000.zip"
    assert (found.which, found.format.name) == ("checkpoint", "sb3 model")
    err = capsys.readouterr().err
    assert err.strip() == (f"relay-eval: {run}: no final model (run interrupted at 2000 game "
                           "steps); playing checkpoints/step_000000001000.zip")  # fmt: skip
    model_formats.find_model(run)
    assert capsys.readouterr().err == ""  # said once per folder
    _touch(run / "best_model.zip")
    assert model_formats.find_model(run).path == run / "best_model.zip"
    _touch(run / "final_model.zip")
    found = model_formats.find_model(run)
    assert (found.path, found.which) == (run / "final_model.zip", "final_model")
    # a BenchMARL run folder: the actor files
    marl = tmp_path / "marl"
    _touch(marl / "checkpoints" / "step_000000000400.pt")
    (marl / "checkpoints" / "checkpoint_400.pt").write_bytes(b"experiment state")
    assert policy_kind(str(marl)) == "torch model"
    assert model_formats.find_model(marl).path == marl / "checkpoints" / "step_000000000400.pt"
    assert model_formats.find_model(tmp_path / "nothing") is None
    empty = tmp_path / "empty"
    empty.mkdir()
    assert model_formats.find_model(empty) is None and policy_kind(str(empty)) == "registered"


def test_the_registry_recognises_each_format_by_its_file() -> None:
    assert [f.name for f in model_formats.FORMATS] == ["set model", "torch model", "sb3 model"]
    assert model_formats.format_of_file("a/b.zip").name == "sb3 model"
    assert model_formats.format_of_file("a/b.pt").name == "torch model"
    assert model_formats.format_of_file("a/b.onnx") is None
    assert (
        policy_kind("missing.zip") == "sb3 model" and policy_kind("pkg.mod:make") == "entry point"
    )
    with pytest.raises(ValueError, match="allowed"):
        model_formats.format_named("onnx model")


def test_relay_eval_plays_an_interrupted_run(tmp_path, relay_train, sb3_tiny, capsys) -> None:
    pytest.importorskip("stable_baselines3")
    from relay_gym.evaluation.cli import main as eval_main

    run = tmp_path / "run"
    args = ["--algo", "ppo", "--agents", "2", "--steps", "200", "--out", run, "--set",
            *sb3_tiny, "eval.n_states=0"]  # fmt: skip
    assert relay_train(*args) == 0
    for p in run.glob("*_model.*"):
        p.unlink()  # as if it had been stopped before its end
    newest = sorted((run / "checkpoints").glob("step_*.zip"))[-1]
    out = tmp_path / "eval"
    capsys.readouterr()
    assert eval_main(["--policy", str(run), "--agents", "2", "--scenario", "iso", "--n-states",
                      "3", "--out", str(out), "--no-progress", "--no-baseline"]) == 0  # fmt: skip
    assert f"playing checkpoints/{newest.name}" in capsys.readouterr().err
    with open(out / "results.csv") as f:
        assert len(list(csv.DictReader(f))) == 3
    desc = model_formats.describe_model(run)
    assert desc.startswith(str(newest)) and "PPO" in desc and "K=2 iso" in desc
