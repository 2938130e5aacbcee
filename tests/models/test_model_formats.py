"""relay_gym.models.formats and run_folder: one registry of model formats; which file plays a
relay-train run folder (final, else best, else the newest checkpoint that loads), said in one
line; relay-eval plays an interrupted run folder (issue 17, item 5); one atomic save whose
partial files relay-train's clean-up removes; the recipe read from the metadata (issue 30)."""

from __future__ import annotations

import csv
import json

import pytest

from relay_gym.evaluation.entry_points import policy_kind
from relay_gym.models import formats as model_formats
from relay_gym.models import run_folder as run_models

#: The fields the SB3 format requires of a model's metadata.
SB3_META = {"format": "relay-gym-sb3", "version": 1, "algorithm": "PPO", "view": "slot",
            "scenario": "iso", "n_agents": 2, "observation": "local", "with_global_state": False,
            "action_type": "continuous"}  # fmt: skip
TORCH_META = {"format": "relay-gym-torch", "version": 1, "algorithm": "mappo", "scenario": "iso",
              "n_agents": 2, "observation": "local", "action_type": "discrete"}  # fmt: skip


def _touch(path, meta: dict | None | str = "sb3") -> None:  # noqa: ANN001
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"model")
    if meta is not None:
        text = json.dumps({"sb3": SB3_META, "torch": TORCH_META}.get(meta, meta))
        model_formats.meta_path(path).write_text(text)


def test_a_run_folder_can_be_asked_for_its_final_or_its_best_model_alone(
    tmp_path, capsys, monkeypatch
) -> None:
    monkeypatch.setattr(run_models, "_ANNOUNCED", set())
    run = tmp_path / "run"
    _touch(run / "checkpoints" / "step_000000000200.zip")
    _touch(run / "best_model.zip")
    found = model_formats.find_model(run, run_model="best_model")
    assert (found.path, found.which) == (run / "best_model.zip", "best_model")
    assert capsys.readouterr().err == ""  # asked for by name: no line about a missing final
    # asked for the final model, an unfinished run has none: no fallback to best or checkpoint
    assert model_formats.find_model(run, run_model="final_model") is None
    _touch(run / "final_model.zip")
    assert model_formats.find_model(run, run_model="final_model").path == run / "final_model.zip"
    assert model_formats.find_model(run, run_model="best_model").path == run / "best_model.zip"
    with pytest.raises(ValueError, match=r"got 'newest'; allowed: final_model, best_model"):
        model_formats.find_model(run, run_model="newest")
    # relay-eval --run-model: what run.json records is the file asked for; a missing one fails
    from relay_gym.evaluation.planning import policy_spec

    spec, source = policy_spec(str(run), "best_model")
    assert spec["path"] == source == str((run / "best_model.zip").resolve())
    (run / "final_model.zip").unlink()
    with pytest.raises(ValueError, match=r"--run-model: run folder .* has no final_model"):
        policy_spec(str(run), "final_model")


def test_unfinished_run_folders_play_their_best_model_then_their_newest_checkpoint(
    tmp_path, capsys, monkeypatch
) -> None:
    monkeypatch.setattr(run_models, "_ANNOUNCED", set())
    run = tmp_path / "run"
    ck = run / "checkpoints"
    _touch(ck / "step_000000000200.zip")
    _touch(ck / "step_000000001000.zip")
    _touch(ck / "step_000000002000.zip", meta=None)  # no metadata: not playable
    _touch(ck / "step_000000002500.zip", meta="{not json")  # metadata that does not read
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
    _touch(marl / "checkpoints" / "step_000000000400.pt", meta="torch")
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


def test_every_format_resolves_a_run_folder_to_final_then_best_then_checkpoint(tmp_path) -> None:
    # load_set_actor found only final_model.set.pt: each format now goes through one resolver
    for fmt in model_formats.FORMATS:
        run = tmp_path / fmt.name.replace(" ", "_")
        ck = run / "checkpoints" / run_models.checkpoint_name(300, fmt.suffix)
        _touch(ck, meta=None)
        model_formats.meta_path(ck).write_text("{}")  # read only through the format: checked
        with pytest.raises(ValueError, match="no final_model"):
            fmt.model_file(run)
        for stem in ("best_model", "final_model"):
            _touch(run / f"{stem}{fmt.suffix}", meta=None)
            assert fmt.model_file(run) == run / f"{stem}{fmt.suffix}"
        assert fmt.model_file(run / "final_model") == run / f"final_model{fmt.suffix}"


def test_the_run_folders_model_files_of_every_format() -> None:
    expected = ["final_model.set.pt", "final_model.set.meta.json", "final_model.pt",
                "final_model.meta.json", "final_model.zip", "best_model.set.pt",
                "best_model.set.meta.json", "best_model.pt", "best_model.meta.json",
                "best_model.zip"]  # fmt: skip
    assert sorted(model_formats.run_model_files()) == sorted(expected)


def test_the_metadata_file_replaces_the_last_suffix() -> None:
    names = [model_formats.meta_path(f"d/m{s}").name for s in model_formats.SUFFIXES]
    assert names == ["m.set.meta.json", "m.meta.json", "m.meta.json"]
    assert model_formats.meta_path("d/m").name == "m.meta.json"


def test_the_atomic_save_leaves_no_partial_file_and_keeps_the_old_one_on_failure(tmp_path):
    from relay_gym.models.atomic import partial_path, write_atomically

    target = tmp_path / "final_model.set.pt"
    assert partial_path(target).name == "final_model.set.partial.pt"
    assert partial_path(tmp_path / "step_1.zip").name == "step_1.partial.zip"
    write_atomically(target, lambda tmp: tmp.write_bytes(b"old"))

    def cut_off(tmp) -> None:  # noqa: ANN001
        tmp.write_bytes(b"ha")
        raise OSError("disk full")

    with pytest.raises(OSError):
        write_atomically(target, cut_off)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["final_model.set.pt"]


def test_a_partial_file_is_one_that_the_run_folders_clean_up_removes(tmp_path) -> None:
    from relay_gym.models.atomic import PARTIAL_MARK, partial_path

    for suffix in model_formats.SUFFIXES:
        for name in (f"best_model{suffix}", f"checkpoints/step_000000000005{suffix}"):
            partial = partial_path(tmp_path / name)
            assert PARTIAL_MARK in partial.name
            _touch(partial)
    # and the resolver never takes one for a model
    assert model_formats.find_model(tmp_path) is None


def test_the_recipe_comes_from_the_metadata_alone() -> None:
    from relay_gym.models.envelope import recipe

    assert recipe({"warm_start": None}) == "from scratch"
    assert recipe({"warm_start": {"expert": "planner", "states": 512}}) == (
        "warm start from planner"
    )
    assert recipe({"algorithm": "mappo"}) == "unknown"  # written before the field existed
    assert recipe({"extra": {"warm_start": {"expert": "baseline"}}}) == "warm start from baseline"
    assert recipe({"warm_start": {"n_states": 5}}) == "unknown"  # no expert named: not guessed


def test_one_recipe_spelling_for_every_form_of_the_warm_start() -> None:
    """The one label (issue 30): the spelling models.csv ships, whatever form the warm start
    takes (a name, config.yaml's mapping, a settings object, the option's True)."""
    from types import SimpleNamespace

    from relay_gym.models.envelope import recipe_label

    assert recipe_label(None) == recipe_label(False) == "from scratch"
    assert recipe_label("planner") == "warm start from planner"
    assert recipe_label({"expert": "planner", "n_states": 1500}) == "warm start from planner"
    assert recipe_label(SimpleNamespace(expert="baseline")) == "warm start from baseline"
    # an expert left out is the setting's default, the baseline
    assert recipe_label({"epochs": 4}) == recipe_label(True) == "warm start from baseline"


def test_the_envelope_records_a_warm_start_only_when_told(tmp_path) -> None:
    from relay_gym.core.config import RelayConfig
    from relay_gym.models.envelope import envelope

    cfg = RelayConfig.for_scenario("dir", 2)
    base = dict(algorithm="x", fields={"n_agents": 2}, versions={"lib_version": "1"})
    meta = envelope("f", 1, cfg, **base)
    assert "warm_start" not in meta and meta["scenario"] == "dir" and meta["game"]["n_agents"] == 2
    assert envelope("f", 1, cfg, warm_start=None, **base)["warm_start"] is None
    with pytest.raises(ValueError, match="warm_start"):
        envelope("f", 1, cfg, warm_start="planner", **base)
