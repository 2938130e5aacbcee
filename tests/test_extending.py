"""The worked examples of docs/extending.md: a toy algorithm record with one defaults entry, a
toy model format and a record list with one more scenario, each through the registries the
package reads its lists from."""

from __future__ import annotations

import json
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from relay_gym.core.scenarios import SCENARIO_RECORDS, Scenario
from relay_gym.training import algorithms, frameworks

DOC = (Path(__file__).resolve().parent.parent / "docs" / "extending.md").read_text()


def _code_blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", DOC, flags=re.S)


# ------------------------------------------------------------------------- an algorithm
@pytest.fixture
def ddpg(tmp_path, monkeypatch):  # noqa: ANN201
    """The page's DDPG record registered (its Python block run) and its defaults entry added to
    a copy of the shipped table; both gone afterwards."""
    record_block = next(b for b in _code_blocks("python") if "AlgorithmRecord(" in b)
    entry = yaml.safe_load(next(b for b in _code_blocks("yaml") if b.startswith("ddpg:")))
    table = yaml.safe_load(frameworks.DEFAULTS_TABLE.read_text())
    path = tmp_path / "defaults.yaml"
    path.write_text(yaml.safe_dump({**table, **entry}))
    namespace: dict = {}
    exec(record_block, namespace)  # noqa: S102 - the docs page's own example
    try:
        algorithms.register_algorithm(namespace["DDPG"])
        monkeypatch.setattr(frameworks, "DEFAULTS_TABLE", path)
        yield algorithms.algorithm_record("ddpg")
    finally:
        algorithms.unregister_algorithm("ddpg")


def test_a_new_algorithm_is_one_record_and_one_defaults_entry(ddpg) -> None:
    import stable_baselines3

    from relay_gym.training.cli import resolve_command
    from relay_gym.training.cli_parser import build_parser

    assert ddpg.library_class_object() is stable_baselines3.DDPG
    assert frameworks.framework_of("ddpg").name == "sb3"
    assert "ddpg" in frameworks.framework_of("ddpg").algorithms
    # relay-train takes it, with its defaults entry, and its warm start
    assert build_parser().parse_args(["--algo", "ddpg", "--out", "r"]).algo == "ddpg"
    s = resolve_command(["--algo", "ddpg", "--agents", "2", "--out", "r"])
    assert (s.action_type, s.n_games) == ("continuous", 16)
    assert dict(s.hyperparams) == {"learning_starts": 1000, "batch_size": 256,
                                   "buffer_size": 300000}  # fmt: skip
    warm = resolve_command(["--algo", "ddpg", "--out", "r", "--warm-start", "planner"])
    assert warm.warm_start.expert == "planner"
    # a bad hyperparameter type is refused by its record, before any framework code runs
    bad = resolve_command(["--algo", "ddpg", "--out", "r", "--set", "hyperparams.batch_size=big"])
    with pytest.raises(ValueError, match="hyperparams.batch_size: got 'big'"):
        frameworks.check_settings(bad)
    with pytest.raises(ValueError, match="ddpg needs continuous actions"):
        frameworks.check_settings(bad.replace(action_type="discrete"))
    # the grid reader knows it too
    grid = {"algorithms": ["ddpg"], "scenarios": ["iso"], "agents": [1], "seeds": [0],
            "steps": 1000}  # fmt: skip
    import importlib

    import relay_gym.sweep.grid as grid_module

    importlib.reload(grid_module)  # its ALGORITHMS list is read at import
    try:
        assert [a.algo for a in grid_module.parse_grid(grid).algorithms] == ["ddpg"]
    finally:
        algorithms.unregister_algorithm("ddpg")
        importlib.reload(grid_module)


def test_a_registered_name_cannot_be_registered_twice() -> None:
    with pytest.raises(ValueError, match="'ppo' is registered already"):
        algorithms.register_algorithm(algorithms.algorithm_record("ppo"))


# ------------------------------------------------------------------------- a model format
def test_a_new_model_format_is_one_module_and_one_record(tmp_path, monkeypatch) -> None:
    from relay_gym.models import formats as model_formats

    module = next(b for b in _code_blocks("python") if "def load_policy" in b)
    (tmp_path / "constant_format.py").write_text(module)  # the page's module, importable
    monkeypatch.syspath_prepend(str(tmp_path))
    block = next(b for b in _code_blocks("python") if "ModelFormat(" in b)
    namespace: dict = {}
    exec(block, namespace)  # noqa: S102 - the docs page's own example
    monkeypatch.setattr(model_formats, "FORMATS", (*model_formats.FORMATS, namespace["CONSTANT"]))
    path = tmp_path / "push.const.json"
    path.write_text(json.dumps({"format": "constant", "action": [0.5, -0.25]}))
    policy = model_formats.load_model(path)
    engine = SimpleNamespace(n_envs=2, n_agents=3, config=SimpleNamespace(action_dim=2))
    actions = policy.act_batch(engine)
    assert actions.shape == (2, 3, 2)
    assert np.array_equal(actions[1, 2], [0.5, -0.25])
    assert model_formats.describe_model(path).endswith("constant action [0.5, -0.25]")
    # a run folder whose final model has the new suffix is played by it
    run = tmp_path / "run"
    run.mkdir()
    (run / "final_model.const.json").write_text(path.read_text())
    found = model_formats.find_model(run)
    assert found.path == run / "final_model.const.json" and found.format.name == "constant model"
    bad = tmp_path / "x.const.json"
    bad.write_text(json.dumps({"format": "other"}))
    with pytest.raises(ValueError, match="not a constant-policy file"):
        model_formats.load_model(bad)


# ------------------------------------------------------------------------- a scenario
WIDE = Scenario("iso-wide", directional=False, jammer=False, gym_id="relay_gym/RelayIsoWide-v0")


def test_the_page_s_scenario_record_is_the_shipped_one() -> None:
    block = next(b for b in _code_blocks("python") if "Scenario(" in b)
    namespace: dict = {}
    exec(block, namespace)  # noqa: S102 - the docs page's own example
    assert namespace["ISO_JAM"] in SCENARIO_RECORDS


def test_a_scenario_record_gives_its_ids_task_and_task_config() -> None:
    from relay_gym.envs.registration import env_ids
    from relay_gym.training.benchmarl_task import task_config_text, task_enum

    records = (*SCENARIO_RECORDS, WIDE)
    ids = env_ids(records)
    assert ids["relay_gym/RelayIsoWide-v0"] == {"directional": False, "jammer": False}
    assert ids["relay_gym/RelayDirJam-v0"] == {"directional": True, "jammer": True}
    assert len(ids) == 6  # Relay-v0 and one per record
    enum = task_enum(records)
    assert [t.name for t in enum] == ["ISO", "ISO_JAM", "DIR", "DIR_JAM", "ISO_WIDE"]
    config = yaml.safe_load(task_config_text(WIDE.name))
    assert config == {
        "scenario": "iso-wide",
        "n_agents": 3,
        "horizon_factor": 1.0,
        "observation": "local",
        "aids": {"bonus": None, "curriculum": None},
    }


def test_the_shipped_task_configs_are_what_the_records_give() -> None:
    from relay_gym.training.benchmarl_task import TASK_CONF, task_config_text

    shipped = sorted(p.name for p in TASK_CONF.glob("*.yaml"))
    assert shipped == sorted(["iso.yaml", "iso_jam.yaml", "dir.yaml", "dir_jam.yaml"])
    for record in SCENARIO_RECORDS:
        assert (TASK_CONF / f"{record.task_name}.yaml").read_text() == task_config_text(record.name)
