"""relay-train's BenchMARL experiment (:class:`relay_gym.training.marl.RunExperiment`) trains
exactly as BenchMARL's own ``Experiment`` on the same settings and seed: its changes of speed
(the collector's env with locked specs, on-policy buffers without the keys the updates never
read) leave every parameter of every loss bit for bit the same."""

from __future__ import annotations

import dataclasses

import pytest

pytest.importorskip("benchmarl")
torch = pytest.importorskip("torch")

from benchmarl.experiment import Experiment  # noqa: E402

from relay_gym.training import marl  # noqa: E402
from relay_gym.training.loader import TrainArgs, resolve_settings  # noqa: E402
from tests.conftest import MARL_OFF_POLICY, MARL_TINY  # noqa: E402


def _settings(algo):
    extra = MARL_OFF_POLICY if algo in ("maddpg", "masac") else []
    args = TrainArgs(
        algo=algo, agents=3, seed=2, overrides=[*MARL_TINY, *extra], defaults="base"
    )  # MAPPO's tuned entry imitates the planner first
    return resolve_settings(args).replace(steps=800, checkpoint_every=10**9)


def _run(cls, settings, folder, **kwargs):
    folder.mkdir(parents=True, exist_ok=True)
    parts = marl.experiment_parts(settings, folder)
    parts["config"] = dataclasses.replace(parts["config"], checkpoint_at_end=False)
    experiment = cls(**parts, **kwargs)
    with marl.quiet_benchmarl():
        experiment.run()
    return experiment


@pytest.mark.parametrize("algo", ["mappo", "maddpg"])
def test_run_experiment_learns_what_benchmarl_learns(tmp_path, algo):
    settings = _settings(algo)
    plain = _run(Experiment, settings, tmp_path / "plain")
    ours = _run(marl.RunExperiment, settings, tmp_path / "ours", run_dir=tmp_path / "ours",
                on_checkpoint=lambda experiment: None)  # fmt: skip
    assert ours.total_frames == plain.total_frames == 800
    expected = plain.losses["agents"].state_dict()
    got = ours.losses["agents"].state_dict()
    assert list(got) == list(expected)
    for name, value in expected.items():
        if isinstance(value, torch.Tensor):
            assert torch.equal(got[name], value), name


def test_on_policy_buffer_keeps_only_what_the_updates_read(tmp_path):
    ours = _run(marl.RunExperiment, _settings("mappo"), tmp_path, run_dir=tmp_path,
                on_checkpoint=lambda experiment: None)  # fmt: skip
    stored = ours.replay_buffers["agents"].storage[:4]
    roots = {key if isinstance(key, str) else key[0] for key in stored.keys(True, True)}
    assert roots.isdisjoint(marl.UNREAD_BY_ON_POLICY_UPDATES)
    for key in (("agents", "observation"), "state", ("agents", "advantage"),
                ("agents", "value_target"), ("agents", "log_prob")):  # fmt: skip
        assert key in stored.keys(True, True)


def test_off_policy_buffer_keeps_the_next_step(tmp_path):
    ours = _run(marl.RunExperiment, _settings("maddpg"), tmp_path, run_dir=tmp_path,
                on_checkpoint=lambda experiment: None)  # fmt: skip
    stored = ours.replay_buffers["agents"].storage[:4]
    assert ("next", "agents", "observation") in stored.keys(True, True)


def test_threads_setting_reaches_torch_and_config_yaml(tmp_path, relay_train, marl_tiny):
    import yaml

    before = torch.get_num_threads()
    out = tmp_path / "run"
    try:
        status = relay_train("--algo", "mappo", "--defaults", "base", "--agents", "2",
                             "--steps", "400", "--out", str(out), "--set", *marl_tiny,
                             "threads=2")  # fmt: skip
        assert status == 0
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)
    saved = yaml.safe_load((out / "config.yaml").read_text())
    assert saved["settings"]["threads"] == 2
    assert relay_train("--algo", "mappo", "--out", str(tmp_path / "bad"), "--set",
                       "threads=0") == 2  # fmt: skip
    assert not (tmp_path / "bad").exists()
