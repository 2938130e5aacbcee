"""relay-eval's command line never drops input (issue 30, item 6): every list option of
``relay-eval`` and of each ``relay-eval plot`` command adds its uses up and every single-valued
option refuses a second use in one line; scenario and K come from a model's metadata when they
are not given (a conflicting one is refused); a model has one label however its path is typed;
the summary and the paired results say how each model was trained (its metadata's
``warm_start``); an unknown label is
answered with the labels present; ``--no-progress`` output has no warnings or colour codes."""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from relay_gym.evaluation import cli as eval_cli
from relay_gym.evaluation.arguments import build_parser
from relay_gym.evaluation.options import CommandParser
from relay_gym.evaluation.plot_cli import build_plot_parser

REPO = Path(__file__).resolve().parents[2]
MODEL_K5 = REPO / "models" / "mappo_iso_K5.pt"  # a shipped MAPPO actor: iso, K = 5


def _commands() -> list[tuple[str, argparse.ArgumentParser]]:
    """(name, parser) of relay-eval and of each relay-eval plot command."""
    plot = build_plot_parser()
    sub = next(a for a in plot._actions if isinstance(a, argparse._SubParsersAction))
    return [("relay-eval", build_parser())] + [
        (f"relay-eval plot {name}", p) for name, p in sub.choices.items()
    ]


def _value(action: argparse.Action, i: int) -> str:
    return str(action.choices[i % len(action.choices)]) if action.choices else str(i + 1)


def _required(parser: argparse.ArgumentParser) -> list[str]:
    """The smallest argv the parser accepts: a value for each required option and positional."""
    argv = []
    for a in parser._actions:
        if a.required:
            argv += ([a.option_strings[0]] if a.option_strings else []) + [_value(a, 0)]
    return argv


def _options(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in parser._actions if a.option_strings and a.nargs != 0]


@pytest.mark.parametrize("name,parser", _commands(), ids=[n for n, _ in _commands()])
def test_every_option_adds_up_or_refuses_a_repeat(name, parser, capsys) -> None:
    assert isinstance(parser, CommandParser)
    options = _options(parser)
    assert options, name
    for action in options:
        opt = action.option_strings[0]
        base = _required(parser)
        if opt in base:  # a required option: its own value is given below
            i = base.index(opt)
            base = base[:i] + base[i + 2 :]
        first, second = _value(action, 0), _value(action, 1)
        if action.nargs in ("+", "*"):
            args = parser.parse_args([*base, opt, first, opt, second])
            convert = action.type or str
            assert getattr(args, action.dest) == [convert(first), convert(second)], (name, opt)
        else:
            with pytest.raises(SystemExit) as exc:
                parser.parse_args([*base, opt, first, opt, first])
            assert exc.value.code == 2, (name, opt)
            err = capsys.readouterr().err.strip().splitlines()[-1]
            assert f"{opt}: given twice" in err and "give it once" in err, (name, opt, err)


def test_relay_eval_plays_every_repeated_policy_scenario_and_k() -> None:
    # issue 30: "--policy passive --policy random plays only random", "--agents 1 --agents 2
    # --scenario iso --scenario dir plays only dir at K = 2"
    args = build_parser().parse_args(["--policy", "passive", "--policy", "random", "--agents",
                                      "1", "--agents", "2", "--scenario", "iso", "--scenario",
                                      "dir", "--n-states", "2"])  # fmt: skip
    args.argv = []
    jobs, _, request = eval_cli.plan(args)
    assert request["policies"] == ["baseline", "passive", "random"]
    assert sorted({(j.scenario, j.config.n_agents) for j in jobs}) == [
        ("dir", 1), ("dir", 2), ("iso", 1), ("iso", 2)]  # fmt: skip
    assert len(jobs) == 4 * 3


def _plan(*argv: str):  # noqa: ANN202
    args = build_parser().parse_args([*argv, "--n-states", "2"])
    args.argv = list(argv)
    return eval_cli.plan(args)


def test_scenario_and_k_come_from_the_models_metadata(tmp_path, monkeypatch) -> None:
    meta = json.loads(MODEL_K5.with_suffix(".meta.json").read_text())
    assert (meta["scenario"], meta["n_agents"]) == ("iso", 5)
    jobs, _, _ = _plan("--policy", str(MODEL_K5))
    assert {(j.scenario, j.config.n_agents) for j in jobs} == {("iso", 5)}
    jobs, _, _ = _plan("--policy", str(MODEL_K5), "--agents", "5", "--scenario", "iso")
    assert {(j.scenario, j.config.n_agents) for j in jobs} == {("iso", 5)}
    # the command: refused before, because --scenario defaulted to all four
    jobs, _, _ = _plan("--policy", str(MODEL_K5), "--agents", "5")
    assert {(j.scenario, j.config.n_agents) for j in jobs} == {("iso", 5)}
    with pytest.raises(ValueError, match=r"^--agents: model .* trained for K=5, requested K=3; "
                       "give --agents 5 or leave it out$"):  # fmt: skip
        _plan("--policy", str(MODEL_K5), "--agents", "3")
    with pytest.raises(ValueError, match=r"^--scenario: model .* trained on 'iso', requested all;"):
        _plan("--policy", str(MODEL_K5), "--scenario", "all")
    # without a model: all four scenarios at K = 3, as before
    jobs, _, _ = _plan("--policy", "passive")
    assert {j.scenario for j in jobs} == {"iso", "iso-jam", "dir", "dir-jam"}


def test_a_model_has_one_label_however_its_path_is_typed(monkeypatch) -> None:
    monkeypatch.chdir(REPO)
    jobs, _, request = _plan("--policy", "models/mappo_iso_K5.pt", "--policy", str(MODEL_K5),
                             "--policy", "./models/../models/mappo_iso_K5.pt")  # fmt: skip
    assert request["policies"] == ["baseline", "models/mappo_iso_K5.pt"]
    assert {j.policy for j in jobs} == {"baseline", "models/mappo_iso_K5.pt"}


def _copy_model(tmp_path: Path, name: str, warm_start: object) -> Path:
    model = tmp_path / f"{name}.pt"
    shutil.copyfile(MODEL_K5, model)
    meta = json.loads(MODEL_K5.with_suffix(".meta.json").read_text())
    # the shipped model's own record (relay-train writes it under "extra") is dropped, so
    # "absent" stands for a model saved before the field existed
    (meta.get("extra") or {}).pop("warm_start", None)
    if warm_start != "absent":
        meta["warm_start"] = warm_start
    model.with_suffix(".meta.json").write_text(json.dumps(meta))
    return model


def test_the_summary_says_how_each_model_was_trained(tmp_path, capsys) -> None:
    models = [_copy_model(tmp_path, "scratch", None),
              _copy_model(tmp_path, "student", {"expert": "planner", "states": 64}),
              _copy_model(tmp_path, "old", "absent")]  # fmt: skip
    out = tmp_path / "eval"
    argv = [a for m in models for a in ("--policy", str(m))]
    assert eval_cli.main([*argv, "--n-states", "2", "--out", str(out), "--no-progress"]) == 0
    with open(out / "summary.csv", newline="") as fh:
        rows = {Path(r["policy"]).stem: r["recipe"] for r in csv.DictReader(fh)}
    assert rows == {"baseline": "", "scratch": "from scratch",
                    "student": "warm start from planner", "old": "unknown"}  # fmt: skip
    table = capsys.readouterr().out
    assert "recipe" in table and "warm start from planner" in table
    with open(out / "results_paired.csv", newline="") as fh:
        paired = {(Path(r["policy"]).stem, r["recipe"]) for r in csv.DictReader(fh)}
    assert paired == {("baseline", ""), ("scratch", "from scratch"),
                      ("student", "warm start from planner"), ("old", "unknown")}  # fmt: skip
    # results.csv: every state's line says the same, 2 states x 4 labels
    with open(out / "results.csv", newline="") as fh:
        lines = [(Path(r["policy"]).stem, r["recipe"]) for r in csv.DictReader(fh)]
    assert len(lines) == 8 and set(lines) == paired


def test_an_unknown_label_lists_the_labels_present(tmp_path, capsys) -> None:
    out = tmp_path / "eval"
    assert eval_cli.main(["--policy", "passive", "--agents", "1", "--scenario", "iso",
                          "--n-states", "2", "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    with pytest.raises(SystemExit):
        eval_cli.main(["plot", "paired", "--results", str(out / "results.csv"), "--policy",
                       "pasive"])  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert err.endswith("no rows of policy 'pasive'; labels present: baseline, passive")


def test_no_progress_prints_no_warnings_or_colour_codes(tmp_path) -> None:
    env = {**os.environ, "PYTHONPATH": str(REPO), "PYTHONWARNINGS": "default"}
    argv = [sys.executable, "-m", "relay_gym.evaluation.cli", "--policy", str(MODEL_K5),
            "--n-states", "2", "--out", str(tmp_path / "eval"), "--no-progress"]  # fmt: skip
    done = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert "Warning" not in done.stderr and "\x1b[" not in done.stdout + done.stderr
    assert "iso  5" in done.stdout  # it did play the model's own game


def test_plot_commands_take_the_game_from_the_models_metadata() -> None:
    from relay_gym.evaluation import plot_cli

    parser = build_plot_parser()
    args = parser.parse_args(["gif", "--policy", str(MODEL_K5)])
    plot_cli._fill_game(args, [args.policy])
    assert (args.scenario, args.agents) == ("iso", [5])
    args = parser.parse_args(["histograms", "--policy", "baseline", "--scenario", "dir"])
    plot_cli._fill_game(args, [args.policy])
    assert (args.scenario, args.agents) == ("dir", [2, 10, 20])  # the command's own default
