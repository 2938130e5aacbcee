"""relay-train's command line (relay_gym.training.cli, cli_parser): a one-value option given
twice is refused in one line, --agents and --set add to their earlier uses; --warm-start and
--device (a tiny run of each framework on the CPU; cuda refused in one line without a GPU); what
--help says; config.yaml's recipe; a resume may change the device only."""

from __future__ import annotations

import argparse
import json

import pytest
import yaml

from relay_gym.training.cli import plan_new, plan_resume, resolve_command
from relay_gym.training.cli_parser import build_parser, train_args
from relay_gym.training.run import RunFolder

#: The options that take one value (hand-written: the test does not ask the parser).
ONE_VALUE = {"--algo": ("ppo", "sac"), "--view": ("slot", "game"), "--critic": ("local", "global"),
             "--scenario": ("iso", "dir"), "--action-type": ("discrete", "continuous"),
             "--steps": ("100", "200"), "--seed": ("0", "1"), "--out": ("a", "b"),
             "--warm-start": ("planner", "baseline"), "--device": ("cpu", "auto"),
             "--hyperparams": ("a.yaml", "b.yaml"), "--defaults": ("tuned", "base")}  # fmt: skip
#: The options that add to their earlier uses, and the flags.
EXTENDING = {"--agents", "--set"}
FLAGS = {"-h", "--help", "--resume", "--no-progress"}


def _argv(option: str, value: str) -> list[str]:
    base = {"--algo": "ppo", "--out": "r"}
    base.pop(option, None)
    return [*(x for kv in base.items() for x in kv), option, value]


def test_every_option_is_one_value_extending_or_a_flag() -> None:
    given = {s for a in build_parser()._actions for s in a.option_strings}
    assert given == set(ONE_VALUE) | EXTENDING | FLAGS


@pytest.mark.parametrize("option", sorted(ONE_VALUE))
def test_a_one_value_option_given_twice_is_refused_in_one_line(option, capsys) -> None:
    first, second = ONE_VALUE[option]
    argv = [*_argv(option, first), option, second]
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(argv)
    assert exc.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert f"{option} given twice" in last and second in last
    # given once it is taken
    ns = build_parser().parse_args(_argv(option, first))
    assert str(getattr(ns, option[2:].replace("-", "_"))) == first


def test_repeated_agents_and_set_add_to_their_earlier_uses() -> None:
    argv = ["--algo", "set-mappo", "--out", "r", "--agents", "1", "--set", "n_games=8",
            "--agents", "3", "5", "--set", "threads=2", "n_games=16"]  # fmt: skip
    args = train_args(build_parser().parse_args(argv), argv)
    assert (args.agents, args.stage_agents) == (1, [1, 3, 5])
    assert args.overrides == ["n_games=8", "threads=2", "n_games=16"]
    s = resolve_command(argv)
    assert (s.n_games, s.threads, list(s.hyperparams["stage_agents"])) == (16, 2, [1, 3, 5])
    # an algorithm of one K refuses several, however they are given
    with pytest.raises(ValueError, match=r"several K \(1 2\)"):
        resolve_command(["--algo", "ppo", "--out", "r", "--agents", "1", "--agents", "2"])


def test_help_says_what_the_warm_start_is_and_what_the_defaults_are() -> None:
    text = " ".join(build_parser().format_help().split())
    for words in ("--warm-start", "warm start", "planner", "imitates", "from scratch"):
        assert words in text
    # the action types a run gets from its defaults, by algorithm (defaults.yaml's base entries)
    assert ("continuous for maddpg, masac, sac, td3; discrete for a2c, ippo, mappo, ppo, "
            "set-mappo (with --warm-start: continuous for a2c, ippo, mappo, ppo, sac, set-mappo, "
            "td3)") in text  # fmt: skip
    assert "never a warm start" in text  # --defaults tuned


@pytest.mark.parametrize("algo", ["ppo", "a2c", "mappo", "ippo", "set-mappo", "sac"])
def test_the_help_s_action_types_are_what_runs_get(algo) -> None:
    expected = "continuous" if algo == "sac" else "discrete"
    assert resolve_command(["--algo", algo, "--out", "r"]).action_type == expected
    warm = resolve_command(["--algo", algo, "--out", "r", "--warm-start", "planner"])
    assert warm.action_type == "continuous"


def test_ppo_on_the_game_view_works_from_its_defaults(tmp_path) -> None:
    args = train_args(
        build_parser().parse_args(
            argv := ["--algo", "ppo", "--view", "game", "--out", str(tmp_path / "r")]
        ),
        argv,
    )
    plan = plan_new(args, RunFolder(args.out))  # the framework's checks pass
    assert plan.settings.view == "game" and plan.settings.warm_start is None
    assert plan.config["recipe"] == {"label": "from scratch", "warm_start": None, "fine_tune": {}}


def test_config_yaml_records_the_warm_start_recipe(tmp_path) -> None:
    argv = ["--algo", "mappo", "--agents", "3", "--warm-start", "planner", "--out",
            str(tmp_path / "r")]  # fmt: skip
    plan = plan_new(train_args(build_parser().parse_args(argv), argv), RunFolder(tmp_path / "r"))
    recipe = plan.config["recipe"]
    assert recipe["label"] == "warm start from planner"
    assert recipe["warm_start"]["expert"] == "planner" and recipe["warm_start"]["n_states"] == 4000
    # the fine-tune settings that came with the option (defaults.yaml mappo.warm_start.base)
    assert recipe["fine_tune"]["action_type"] == "continuous"
    assert recipe["fine_tune"]["hyperparams.experiment.lr"] == 3e-5
    assert recipe["fine_tune"]["hyperparams.algorithm.clip_epsilon"] == 0.1
    assert recipe["fine_tune"]["aids"] == {"bonus": None, "curriculum": None}  # no aids


def test_set_mappo_float_settings_are_checked_before_the_run(tmp_path) -> None:
    def plan(*sets: str):  # noqa: ANN202
        argv = ["--algo", "set-mappo", "--out", str(tmp_path / "r"), "--set", *sets]
        return plan_new(train_args(build_parser().parse_args(argv), argv),
                        RunFolder(tmp_path / "r"))  # fmt: skip

    ok = plan("hyperparams.lr=1e-4")
    assert ok.settings.hyperparams["lr"] == 1e-4 and isinstance(
        ok.settings.hyperparams["lr"], float
    )
    for bad, message in (
        ("hyperparams.lr=fast", "hyperparams.lr: got 'fast'"),
        ("hyperparams.clip=true", "hyperparams.clip: got True"),
        ("hyperparams.gae_lambda=[1]", "hyperparams.gae_lambda"),
        ("hyperparams.stage_steps=2.5", "hyperparams.stage_steps: got 2.5"),
    ):
        with pytest.raises(ValueError, match=message):  # fmt: skip
            plan(bad)
    assert not (tmp_path / "r").exists()


def test_device_is_resolved_saved_and_refused_when_absent() -> None:
    import torch

    auto = "cuda:0" if torch.cuda.is_available() and torch.cuda.device_count() else "cpu"
    assert resolve_command(["--algo", "sac", "--out", "r"]).device == auto
    assert resolve_command(["--algo", "sac", "--out", "r", "--device", "cpu"]).device == "cpu"
    with pytest.raises(ValueError, match="--device cuda:99: this machine has"):
        resolve_command(["--algo", "sac", "--out", "r", "--device", "cuda:99"])
    with pytest.raises(ValueError, match="--device: got 'gpu'"):
        resolve_command(["--algo", "sac", "--out", "r", "--device", "gpu"])


def _saved_run(tmp_path, device: str) -> RunFolder:
    settings = resolve_command(["--algo", "sac", "--agents", "1", "--out", "r", "--set",
                                "hyperparams.buffer_size=1000"]).to_dict()  # fmt: skip
    settings["device"] = device
    run = RunFolder(tmp_path / "run")
    (run.path / "checkpoints").mkdir(parents=True)
    (run.path / "config.yaml").write_text(yaml.safe_dump({"settings": settings}))
    return run


def _resume(run: RunFolder, *extra: str):  # noqa: ANN202
    argv = ["--algo", "sac", "--out", str(run.path), "--resume", *extra]
    return plan_resume(train_args(build_parser().parse_args(argv), argv), run)


def test_a_resume_may_change_the_device_and_nothing_else(tmp_path) -> None:
    run = _saved_run(tmp_path, "cuda:99")  # saved on a machine with many GPUs
    with pytest.raises(ValueError, match="--device cuda:99: this machine has"):
        _resume(run)
    plan = _resume(run, "--device", "cpu")
    assert plan.settings.device == "cpu" and plan.config["settings"]["device"] == "cpu"
    assert plan.config["resumes"][-1]["device"] == "cpu"
    with pytest.raises(ValueError, match="changes --warm-start"):
        _resume(run, "--device", "cpu", "--warm-start", "planner")


def test_parse_error_for_a_bad_agents_is_one_line() -> None:
    ns = argparse.Namespace(**{**vars(build_parser().parse_args(["--algo", "ppo", "--out", "r"])),
                               "agents": ["0"]})  # fmt: skip
    with pytest.raises(ValueError, match="--agents: got '0'"):
        train_args(ns, [])


#: A tiny run of each framework, through relay-train's main: (--algo, --agents, --steps, --set).
TINY_RUNS = {
    "ppo": ("1", "64", ["n_games=4", "hyperparams.n_steps=16", "hyperparams.batch_size=64",
                        "eval.n_states=4", "eval.every=64"]),
    "mappo": ("1", "400", ["n_games=10", "hyperparams.frames_per_batch=400", "eval.n_states=4",
                           "eval.every=400", "checkpoint_every=400",
                           "hyperparams.model.num_cells=[16,16]"]),
    "set-mappo": ("1", "16", ["n_games=4", "hyperparams.stage_steps=16", "hyperparams.n_steps=4",
                              "hyperparams.minibatches=2", "hyperparams.epochs=1",
                              "hyperparams.hidden=8", "hyperparams.embed=8", "eval.n_states=4",
                              "eval.every=16", "checkpoint_every=16"]),
}  # fmt: skip


def _tiny(algo: str, out, device: str) -> list[str]:  # noqa: ANN001
    agents, steps, sets = TINY_RUNS[algo]
    return ["--algo", algo, "--agents", agents, "--steps", steps, "--out", str(out),
            "--device", device, "--set", *sets]  # fmt: skip


@pytest.mark.parametrize("algo", sorted(TINY_RUNS))
def test_device_cpu_trains_and_is_saved(tmp_path, relay_train, algo) -> None:
    out = tmp_path / "r"
    assert relay_train(*_tiny(algo, out, "cpu")) == 0
    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["settings"]["device"] == "cpu"
    assert config["sources"]["set_by"]["device"] == "command line"
    assert json.loads((out / "status.json").read_text())["state"] == "finished"


@pytest.mark.parametrize("algo", sorted(TINY_RUNS))
def test_device_cuda_without_a_gpu_is_refused_in_one_line(tmp_path, relay_train, capsys,
                                                          algo) -> None:  # fmt: skip
    import torch

    if torch.cuda.is_available() and torch.cuda.device_count() > 0:
        pytest.skip("this machine has a GPU")
    out = tmp_path / "r"
    assert relay_train(*_tiny(algo, out, "cuda")) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["relay-train: error: --device cuda: this machine has no GPU that torch can "
                   "use; give --device cpu or auto (a --resume may change the device)"]  # fmt: skip
    assert not out.exists()
