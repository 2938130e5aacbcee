"""relay_gym.models.run_folder: the one reader of status.json, and the TensorBoard unit."""

from __future__ import annotations

import json

import yaml

from relay_gym.models.run_folder import read_status, slots_per_game_step


def test_read_status_is_the_mapping_or_empty(tmp_path) -> None:
    assert read_status(tmp_path) == {}  # no status.json
    (tmp_path / "status.json").write_text("{not json")
    assert read_status(tmp_path) == {}
    (tmp_path / "status.json").write_text("[1, 2]")  # JSON, but not a mapping
    assert read_status(tmp_path) == {}
    (tmp_path / "status.json").write_text(json.dumps({"state": "finished", "game_steps": 500}))
    assert read_status(tmp_path) == {"state": "finished", "game_steps": 500}


def test_slots_per_game_step_recorded_else_the_old_rule(tmp_path) -> None:
    def config(doc: dict) -> None:
        (tmp_path / "config.yaml").write_text(yaml.safe_dump(doc))

    assert slots_per_game_step(tmp_path) == 1  # no config.yaml
    config({"tb_steps_per_game_step": 4, "framework": "sb3", "settings": {"agents": 3}})
    assert slots_per_game_step(tmp_path) == 4  # recorded: taken as it is
    # not recorded (older folders): SB3 on the slot view counts one step per drone slot, K = 5
    config({"framework": "sb3", "settings": {"view": "slot", "agents": 5}})
    assert slots_per_game_step(tmp_path) == 5
    config({"framework": "sb3", "settings": {"view": "game", "agents": 5}})
    assert slots_per_game_step(tmp_path) == 1
    config({"framework": "benchmarl", "settings": {"view": "slot", "agents": 5}})
    assert slots_per_game_step(tmp_path) == 1
