"""relay-sweep's command line never drops input (issue 30, item 6): each single-valued option of
``relay-sweep`` and of ``relay-sweep report`` refuses a second use in one line (exit status 2)
instead of keeping its last use; a flag may be repeated."""

from __future__ import annotations

import argparse

import pytest

from relay_gym.evaluation.options import CommandParser
from relay_gym.sweep import cli as sweep_cli

#: (option, two values it accepts) of each parser, written out so that a dropped check fails here.
SWEEP = [("--backend", "local", "ray"), ("--address", "auto", "host:6379"),
         ("--max-concurrent", "2", "3"), ("--cpus-per-run", "1", "2"),
         ("--out", "a", "b")]  # fmt: skip
REPORT = [("--report-dir", "a", "b"), ("--bootstrap", "10", "20"),
          ("--bootstrap-seed", "1", "2"), ("--grid", "g.yaml", "h.yaml")]  # fmt: skip
#: Options whose uses add up (each use is kept): ``--only``.
ADDING = {"--only"}
CASES = [("relay-sweep", sweep_cli.build_parser, ["grid.yaml"], *c) for c in SWEEP] + [
    ("relay-sweep report", sweep_cli.build_report_parser, ["out"], *c) for c in REPORT
]


def _valued_options(parser: argparse.ArgumentParser) -> set[str]:
    return {a.option_strings[0] for a in parser._actions if a.option_strings and a.nargs != 0}


def test_the_cases_cover_every_option_that_takes_a_value() -> None:
    assert _valued_options(sweep_cli.build_parser()) == {c[0] for c in SWEEP} | ADDING
    assert _valued_options(sweep_cli.build_report_parser()) == {c[0] for c in REPORT}
    assert isinstance(sweep_cli.build_parser(), CommandParser)
    assert isinstance(sweep_cli.build_report_parser(), CommandParser)


@pytest.mark.parametrize("command,build,base,opt,first,second", CASES,
                         ids=[f"{c[0]} {c[3]}" for c in CASES])  # fmt: skip
def test_a_repeated_option_is_refused_in_one_line(command, build, base, opt, first, second,
                                                  capsys) -> None:  # fmt: skip
    parser = build()
    once = parser.parse_args([*base, opt, first])
    assert str(getattr(once, parser._option_string_actions[opt].dest)) == first
    with pytest.raises(SystemExit) as exc:
        parser.parse_args([*base, opt, first, opt, second])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == (f"{command}: error: {opt}: given twice ({shown(first)}, then "
                       f"{shown(second)}); give it once")  # fmt: skip


def test_only_keeps_every_use() -> None:
    args = sweep_cli.build_parser().parse_args(["grid.yaml", "--only", "K=1", "--only", "seed=2"])
    assert args.only == ["K=1", "seed=2"]


def shown(text: str) -> str:
    """How the refusal shows a value: its converted form's repr (numbers unquoted)."""
    return text if text.isdigit() else repr(text)


def test_the_console_entry_refuses_a_repeat_before_reading_the_grid(tmp_path, capsys) -> None:
    missing = str(tmp_path / "absent.yaml")  # never opened: the command line is refused first
    with pytest.raises(SystemExit) as exc:
        sweep_cli.main([missing, "--out", "a", "--out", "b"])
    assert exc.value.code == 2
    assert "--out: given twice ('a', then 'b'); give it once" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        sweep_cli.main(["report", str(tmp_path), "--bootstrap", "5", "--bootstrap", "6"])
    assert exc.value.code == 2


def test_flags_may_be_repeated() -> None:
    args = sweep_cli.build_parser().parse_args(["g.yaml", "--dry-run", "--dry-run", "--force"])
    assert args.dry_run and args.force and not args.no_progress
    report = sweep_cli.build_report_parser().parse_args(["out", "--plots", "--plots"])
    assert report.plots and not report.no_figures
