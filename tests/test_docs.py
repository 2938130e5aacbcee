"""The README and the docs pages as a user copies from them.

* every ``python`` block runs (in a scratch folder that sees the repository's ``models/``,
  ``train/`` and ``docs/``);
* every ``relay-eval`` / ``relay-train`` / ``relay-sweep`` line of a ``bash`` block parses with
  the real argument parsers, and a ``relay-eval`` run whose policies and state files are in the
  repository passes the harness's pre-flight checks (the jobs are planned and every policy is
  built and checked on a few states) before anything would be written;
* every ``relay-train`` line (but ``--resume``) goes through relay-train's own checks, settings
  resolved and the framework's check passed, up to where training would start;
* a ``bash`` block marked ``run`` is executed as printed (after its replacements: small budgets);
  any other ``bash`` block holds only commands that are checked without running them: a script's
  or module's arguments go through its own parser (``python X``), ``pip install`` through pip's,
  with the extras and pinned versions of the environment, ``make`` targets dry-run, ``ray``
  through Ray's parser, test and ``sbatch`` files exist; a usage pattern with placeholders is a
  ``text`` block, never a ``bash`` one;
* no table of the site is wider than the page at 1,400 px (its columns' least widths);
* the navigation lists only pages that exist, and the build fails on a missing one;
* no page is over 2,000 words, the hand-written pages hold under 20,000 in all, the README stays
  at most 250 lines, and no page points outside the repository or speaks of the machine the
  project was built on.

A page marks its blocks with HTML comments just above the fence (invisible on the site):
``<!-- docs-test: replace OLD => NEW -->`` (applied before running),
``<!-- docs-test: run -->`` (a bash block is executed), ``<!-- docs-test: needs MODULE -->``
(skipped where MODULE is not installed) and ``<!-- docs-test: after PAGE -->`` (runs in the
scratch folder of PAGE's ``run`` blocks, after them).
"""

from __future__ import annotations

import os
import re
import shlex
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
COMMANDS = ("relay-eval", "relay-train", "relay-sweep")
_FENCE = re.compile(r"^(?P<indent>\s*)```(?P<lang>[\w-]*)\s*$")
_DIRECTIVE = re.compile(r"^\s*<!-- docs-test: (?P<what>.*?) -->\s*$")


@dataclass
class Block:
    page: Path
    line: int
    lang: str
    code: str
    replace: list[tuple[str, str]] = field(default_factory=list)
    run: bool = False
    needs: list[str] = field(default_factory=list)
    after: str | None = None

    @property
    def name(self) -> str:
        return f"{self.page.relative_to(REPO)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of ``page`` with the directives just above each."""
    out, lines, i = [], page.read_text().splitlines(), 0
    pending: list[str] = []
    while i < len(lines):
        d = _DIRECTIVE.match(lines[i])
        if d:
            pending.append(d.group("what"))
            i += 1
            continue
        m = _FENCE.match(lines[i])
        if not m or not m.group("lang"):
            if lines[i].strip():
                pending = []
            i += 1
            continue
        indent, start, body = len(m.group("indent")), i + 1, []
        i += 1
        while i < len(lines) and not re.match(r"^\s*```\s*$", lines[i]):
            body.append(lines[i][indent:])
            i += 1
        block = Block(page, start, m.group("lang"), "\n".join(body) + "\n")
        for what in pending:
            if what == "run":
                block.run = True
            elif what.startswith("needs "):
                block.needs.append(what[len("needs ") :].strip())
            elif what.startswith("after "):
                block.after = what[len("after ") :].strip()
            elif what.startswith("replace "):
                old, new = what[len("replace ") :].split(" => ", 1)
                assert old in block.code, f"{block.name}: replace {old!r}: not in the block"
                block.replace.append((old, new))
            else:
                raise AssertionError(f"{block.name}: unknown docs-test directive {what!r}")
        pending = []
        out.append(block)
        i += 1
    return out


ALL = [b for page in PAGES for b in blocks(page)]
PYTHON = [b for b in ALL if b.lang == "python" and b.after is None]
BASH = [b for b in ALL if b.lang == "bash"]
RUN = [b for b in ALL if b.lang == "bash" and b.run]


def command_lines(code: str) -> list[list[str]]:
    """The commands of a bash block: continuation lines joined, comments dropped, split at
    ``&&``, ``;`` and ``|``; environment variables expanded."""
    out = []
    for line in code.replace("\\\n", " ").splitlines():
        words = shlex.split(os.path.expandvars(line), comments=True)
        current: list[str] = []
        for w in [*words, "&&"]:
            if w in ("&&", ";", "|", "||"):
                if current:
                    out.append(current)
                current = []
            else:
                current.append(w)
    return out


def test_the_pages_have_code_to_test() -> None:
    assert len(PYTHON) >= 10 and len(BASH) >= 20


def test_readme_is_short() -> None:
    assert len((REPO / "README.md").read_text().splitlines()) <= 250


#: Pages and data the site shows: none may name a path outside the repository.
SHOWN = [*PAGES, *sorted((REPO / "docs" / "data").rglob("*.json"))]
#: Words of a lab notebook: the machine the project was built on, its load, the people at work.
MACHINE_WORDS = ("SPEC.md", "this machine", "load average", "engineer", "loaded machine",
                 "busier machine", "idle machine", "beside another training", "shared machine",
                 "the machine was", "2-core machine")  # fmt: skip
#: Hand-written pages (generated tables and data aside).
HAND_WRITTEN = [
    p for p in PAGES[1:]
    if not {"generated", "data"} & set(p.relative_to(REPO).parts)
    and not (p.name == "report.md" and p.parent.name.startswith("sweep_"))  # relay-sweep report's
]  # fmt: skip


@pytest.mark.parametrize("page", SHOWN, ids=lambda p: str(p.relative_to(REPO)))
def test_no_links_outside_the_repository(page: Path) -> None:
    text = page.read_text()
    for bad in ("../shared", "/work/", "/tmp/", "SPEC.md"):
        assert bad not in text, f"{page.relative_to(REPO)}: names {bad!r}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_no_tracker_or_machine_words(page: Path) -> None:
    text = page.read_text()
    for bad in MACHINE_WORDS:
        assert bad.lower() not in text.lower(), f"{page.relative_to(REPO)}: {bad!r}"
    assert not re.search(r"\bissue \d+", text), f"{page.relative_to(REPO)}: an issue number"


def _words(page: Path) -> int:
    return len(page.read_text().split())


@pytest.mark.parametrize("page", HAND_WRITTEN, ids=lambda p: str(p.relative_to(REPO)))
def test_no_page_is_over_2000_words(page: Path) -> None:
    assert _words(page) <= 2000, f"{page.relative_to(REPO)}: {_words(page)} words"


def test_the_hand_written_pages_are_under_20000_words() -> None:
    total = sum(_words(p) for p in HAND_WRITTEN)
    assert total < 20000, f"{total} words in {len(HAND_WRITTEN)} hand-written pages"


def _nav_pages(nav: list) -> list[str]:
    out = []
    for item in nav:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        out += _nav_pages(value) if isinstance(value, list) else [value]
    return out


def _nav_hook():  # noqa: ANN202 - the hook module
    import importlib.util

    spec = importlib.util.spec_from_file_location("nav_pages", REPO / "docs/hooks/nav_pages.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_nav_lists_only_pages_that_exist() -> None:
    import yaml

    nav = yaml.safe_load((REPO / "mkdocs.yml").read_text())["nav"]
    pages = _nav_pages(nav)
    assert len(pages) >= 30
    assert [p for p in pages if not (REPO / "docs" / p).is_file()] == []


def test_the_build_fails_on_a_missing_nav_page(tmp_path: Path) -> None:
    pytest.importorskip("mkdocs")
    from mkdocs.exceptions import PluginError

    (tmp_path / "here.md").write_text("# here\n")
    hook = _nav_hook()
    nav = [{"Home": "here.md"}, {"Section": [{"Gone": "gone.md"}, "https://example.org/x.md"]}]
    assert hook.missing_pages(nav, tmp_path) == ["gone.md"]
    with pytest.raises(PluginError, match="gone.md"):
        hook.on_config({"nav": nav, "docs_dir": str(tmp_path)})
    assert hook.on_config({"nav": nav[:1], "docs_dir": str(tmp_path)})["nav"] == nav[:1]


@pytest.fixture
def scratch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    for name in ("models", "train", "docs"):
        (tmp_path / name).symlink_to(REPO / name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path


def _needs(block: Block) -> None:
    for module in block.needs:
        pytest.importorskip(module)


def _run_python(block: Block) -> None:
    code = block.code
    for old, new in block.replace:
        code = code.replace(old, new)
    compiled = compile(code, block.name, "exec")
    _needs(block)
    exec(compiled, {"__name__": "__docs__"})


@pytest.mark.parametrize("block", PYTHON, ids=lambda b: b.name)
def test_python_block_runs(block: Block, scratch: Path) -> None:
    _run_python(block)


def _parser(argv: list[str]):  # noqa: ANN202 - an ArgumentParser
    if argv[0] == "relay-eval" and argv[1:2] == ["export"]:
        from relay_gym.evaluation.interop_cli import build_parser as build_export_parser

        return build_export_parser(), argv[2:]
    if argv[0] == "relay-eval" and argv[1:2] == ["plot"]:
        from relay_gym.evaluation.plot_cli import build_plot_parser

        return build_plot_parser(), argv[2:]
    if argv[0] == "relay-eval":
        from relay_gym.evaluation.cli import build_parser

        return build_parser(), argv[1:]
    if argv[0] == "relay-train":
        from relay_gym.training.cli import build_parser

        return build_parser(), argv[1:]
    if argv[1:2] == ["report"]:
        from relay_gym.sweep.cli import build_report_parser

        return build_report_parser(), argv[2:]
    from relay_gym.sweep.cli import build_parser

    return build_parser(), argv[1:]


#: A word of a usage pattern rather than of a command: an upper-case placeholder (MODEL, K,
#: RUN_DIR), optionally in brackets, or an ellipsis.
_PLACEHOLDER = re.compile(r"^\[?[A-Z][A-Z0-9_]*\]?$|^\[?\.\.\.\]?$|^\[[A-Z]")


def _in_repo(word: str) -> bool:
    path = REPO / word
    return path.is_file() and word.startswith("models/")


def _preflight(args) -> None:  # noqa: ANN001 - parsed relay-eval arguments
    """Plan the run on a few states and build and check every policy, as relay-eval does
    before it writes anything."""
    from relay_gym.evaluation.cli import plan
    from relay_gym.evaluation.policies import policy_names
    from relay_gym.evaluation.runner import check_job_policy

    if not all(p in policy_names() or _in_repo(p) for p in args.policy):
        return  # a run folder or file the user makes first (RUN_DIR, runs/...): parsed only
    if args.states is not None:
        return  # a state file of the user's
    args.n_states = min(args.n_states or 4, 4)
    jobs, _, _ = plan(args)
    for job in jobs:
        check_job_policy(job, args.policy_seed)


COMMAND_LINES = [(b, argv) for b in BASH for argv in command_lines(b.code) if argv[0] in COMMANDS]


@pytest.mark.parametrize(
    ("block", "argv"), COMMAND_LINES, ids=[f"{b.name}:{' '.join(a)[:60]}" for b, a in COMMAND_LINES]
)
def test_command_line_parses(block: Block, argv: list[str], scratch: Path) -> None:
    if argv[0] == "relay-sweep":
        pytest.importorskip("relay_gym.sweep.cli")
    patterns = [w for w in argv[1:] if _PLACEHOLDER.match(w)]
    assert not patterns, f"{block.name}: placeholders {patterns}: a usage pattern is a text block"
    parser, rest = _parser(argv)
    try:
        args = parser.parse_args(rest)
    except SystemExit as exc:
        if exc.code == 0 and ("--help" in rest or "-h" in rest):
            return
        raise AssertionError(f"{block.name}: {' '.join(argv)}: refused by the parser") from None
    if argv[0] == "relay-eval" and argv[1:2] not in (["plot"], ["export"]):
        from relay_gym.evaluation.cli import check_args

        args.argv = rest
        check_args(parser, args)
        _preflight(args)


#: Commands a ``run`` block must not execute (they change the environment or need a cluster):
#: a block of them is checked without running.
NEVER_RUN = ("pip", "make", "ray", "sbatch")
#: ``python -m MODULE`` lines checked in their own way rather than through the module's parser.
_OWN_CHECK_MODULES = ("venv", "pytest")


def _strip_prefix(argv: list[str]) -> list[str]:
    """``taskset -c CPUS COMMAND`` as COMMAND (taskset must exist)."""
    if argv[:2] == ["taskset", "-c"] and len(argv) > 3:
        import shutil

        assert shutil.which("taskset"), "taskset is not installed"
        return argv[3:]
    return argv


def _script_lines() -> list[list[str]]:
    """The ``python SCRIPT ...`` and ``python -m MODULE ...`` lines of the blocks not run."""
    out = []
    for block in BASH:
        for argv in map(_strip_prefix, command_lines(block.code)):
            if block.run or argv[0] != "python" or len(argv) < 2:
                continue
            if argv[1] == "-m" and argv[2] in _OWN_CHECK_MODULES:
                continue
            out.append(argv)
    return out


#: Runs each script or module of argv 1 up to its argument parser's verdict, in one process.
_PARSE_ONLY = """
import argparse, json, runpy, sys
class Parsed(BaseException):
    pass
_parse = argparse.ArgumentParser.parse_args
def parse_args(self, args=None, namespace=None):
    _parse(self, args, namespace)
    raise Parsed()
argparse.ArgumentParser.parse_args = parse_args
lines, out, verdicts = json.loads(sys.argv[1]), sys.argv[2], []
for argv in lines:
    module = argv[1] == "-m"
    sys.argv = [argv[2], *argv[3:]] if module else argv[1:]
    try:
        if module:
            runpy.run_module(argv[2], run_name="__main__", alter_sys=True)
        else:
            runpy.run_path(argv[1], run_name="__main__")
        verdicts.append("ran without parsing its arguments")
    except Parsed:
        verdicts.append("ok")
    except SystemExit as exc:
        verdicts.append(f"refused (exit {exc.code})")
    except BaseException as exc:
        verdicts.append(repr(exc))
open(out, "w").write(json.dumps(verdicts))
"""


def _source(argv: list[str]) -> str:
    if argv[1] != "-m":
        path = REPO / argv[1]
        assert path.is_file(), f"{argv[1]}: no such script"
        return path.read_text()
    import importlib.util

    spec = importlib.util.find_spec(argv[2])
    assert spec is not None and spec.origin, f"{argv[2]}: no such module"
    return Path(spec.origin).read_text()


@pytest.fixture(scope="module")
def parsed_scripts(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """Every script line's verdict: its own argument parser's, stopped before it runs."""
    import json
    import subprocess

    lines = _script_lines()
    for argv in lines:  # never start one that would run without an argparse parser to stop it
        assert "parse_args(" in _source(argv), f"{' '.join(argv)}: parses no arguments"
    tmp = tmp_path_factory.mktemp("parse")
    for name in ("models", "train", "docs", "benchmarks"):
        (tmp / name).symlink_to(REPO / name)
    out = tmp / "verdicts.json"
    done = subprocess.run([sys.executable, "-c", _PARSE_ONLY, json.dumps(lines), str(out)],
                          cwd=tmp, env=_shell_env(tmp), capture_output=True, text=True,
                          timeout=300)  # fmt: skip
    assert out.exists(), done.stderr[-3000:]
    return {" ".join(a): v for a, v in zip(lines, json.loads(out.read_text()), strict=True)}


def _check_pip(argv: list[str]) -> None:
    """pip's own parser accepts the line; each extra is one of pyproject.toml's and each pinned
    package is installed at that version."""
    from importlib.metadata import PackageNotFoundError, version

    from packaging.requirements import Requirement
    from pip._internal.commands import create_command

    try:
        import tomllib
    except ImportError:  # Python 3.10
        tomllib = pytest.importorskip("tomli")
    assert argv[1] == "install", f"{' '.join(argv)}: only pip install is checked"
    try:
        options, args = create_command("install").parse_args(argv[2:])
    except SystemExit:
        raise AssertionError(f"{' '.join(argv)}: refused by pip's parser") from None
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    for req in [*options.editables, *args]:
        if req.startswith("."):
            named = re.findall(r"[\w-]+", req.partition("[")[2])
            assert set(named) <= set(extras), f"{req}: extras {set(named) - set(extras)} unknown"
            continue
        r = Requirement(req)
        try:
            have = version(r.name)
        except PackageNotFoundError:
            raise AssertionError(f"{req}: {r.name} is not installed here") from None
        assert r.specifier.contains(have, prereleases=True), f"{req}: {have} installed"


def _check_ray(argv: list[str]) -> None:
    import click
    from ray.scripts.scripts import cli

    command = cli.get_command(None, argv[1])
    assert command is not None, f"ray {argv[1]}: no such command"
    try:
        command.make_context(argv[1], argv[2:])
    except click.ClickException as exc:
        raise AssertionError(f"{' '.join(argv)}: {exc}") from None


def _check_line(argv: list[str], venvs: list[str], parsed: dict[str, str]) -> None:
    import subprocess

    line = " ".join(argv)
    if argv[0] == "python" and argv[1:3] == ["-m", "venv"]:
        venvs.append(argv[-1])
    elif argv[0] == "python" and argv[1:3] == ["-m", "pytest"]:
        files = [a for a in argv[3:] if not a.startswith("-")]
        for f in files:
            assert (REPO / f).is_file() and "def test_" in (REPO / f).read_text(), f"{f}: no tests"
    elif argv[0] == "python":
        assert parsed[line] == "ok", f"{line}: {parsed[line]}"
    elif argv[0] == "source":
        assert argv[1].removesuffix("/bin/activate") in venvs, f"{line}: no such venv made above"
    elif argv[0] == "pip":
        _check_pip(argv)
    elif argv[0] == "make":
        done = subprocess.run(["make", "-n", "-C", str(REPO), *argv[1:]], capture_output=True,
                              text=True, timeout=60)  # fmt: skip
        assert done.returncode == 0, f"{line}: {done.stderr.strip()}"
    elif argv[0] == "ray":
        _check_ray(argv)
    elif argv[0] == "sbatch":
        script = REPO / argv[1]
        assert script.is_file(), f"{line}: no such script"
        assert subprocess.run(["bash", "-n", str(script)]).returncode == 0, f"{line}: bad syntax"
        assert all((REPO / a).is_file() for a in argv[2:]), f"{line}: a file is missing"
    elif argv[0] == "export":
        assert all(re.fullmatch(r"[A-Z_][A-Z0-9_]*=\S*", a) for a in argv[1:]), line
    else:
        raise AssertionError(f"{line}: neither run nor checked: mark the block run")


@pytest.mark.parametrize("block", BASH, ids=lambda b: b.name)
def test_every_bash_command_is_tested(block: Block, parsed_scripts: dict[str, str]) -> None:
    """A bash block is run, or each of its commands is checked without running: the project's
    commands by their parsers (test_command_line_parses), the others here."""
    venvs: list[str] = []
    for argv in map(_strip_prefix, command_lines(block.code)):
        if block.run:
            assert argv[0] not in NEVER_RUN, f"{block.name}: {argv[0]} is never run here"
        elif argv[0] not in COMMANDS:
            _check_line(argv, venvs, parsed_scripts)


#: A ``text`` block's line that starts with a project command must hold a placeholder (it is a
#: usage pattern); one without is a command and belongs in a ``bash`` block, where it is tested.
@pytest.mark.parametrize("block", [b for b in ALL if b.lang == "text"], ids=lambda b: b.name)
def test_a_text_block_command_is_a_pattern(block: Block) -> None:
    for line in block.code.splitlines():
        words = line.split()
        if words and words[0] in COMMANDS:
            assert any(_PLACEHOLDER.match(w) for w in words[1:]), f"{block.name}: {line!r}"


def _shell_env(tmp: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["MPLBACKEND"] = "Agg"
    env["HOME"] = str(tmp)  # the derived budget's disk cache, Ray's and TensorBoard's files
    return env


RUN_PAGES = sorted({b.page for b in RUN})


@pytest.mark.slow
@pytest.mark.parametrize("page", RUN_PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_run_blocks_run_as_printed(page: Path, scratch: Path) -> None:
    """The page's ``run`` blocks, in order, in one scratch folder (small budgets through their
    replacements), then every block of any page marked ``after`` this one."""
    import subprocess

    for block in [b for b in RUN if b.page == page]:
        code = block.code
        for old, new in block.replace:
            code = code.replace(old, new)
        done = subprocess.run(["bash", "-euo", "pipefail", "-c", code], cwd=scratch,
                              env=_shell_env(scratch), capture_output=True, text=True,
                              timeout=600)  # fmt: skip
        tail = (done.stdout + done.stderr)[-3000:]
        assert done.returncode == 0, f"{block.name}: exit {done.returncode}\n{tail}"
    name = str(page.relative_to(REPO / "docs"))
    for block in [b for b in ALL if b.after == name]:
        if block.lang == "python":
            try:
                _run_python(block)
            except pytest.skip.Exception:
                continue  # an optional package (marl-eval, rliable) that is not installed


TRAIN_LINES = [
    (b, argv) for b, argv in COMMAND_LINES
    if argv[0] == "relay-train" and "--resume" not in argv
    and not any(_PLACEHOLDER.match(w) for w in argv[1:])
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize(
    ("block", "argv"), TRAIN_LINES, ids=[f"{b.name}:{' '.join(a)[:60]}" for b, a in TRAIN_LINES]
)
def test_relay_train_command_is_accepted(
    block: Block,
    argv: list[str],
    scratch: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture,
) -> None:
    """relay-train runs the printed command through every check (its settings resolved from the
    defaults table, ``--hyperparams`` and ``--set``, the framework's own check, the folder) and
    stops where training would start; ``--resume`` lines need a run first and are parsed only."""
    from relay_gym.training import cli

    started = []
    monkeypatch.setattr(cli, "execute", lambda plan, run, progress: started.append(plan) or 0)
    try:
        status = cli.main(argv[1:])
    except SystemExit as exc:
        status = exc.code
    refusal = capsys.readouterr().err.strip()
    assert status == 0 and len(started) == 1, f"{block.name}: {' '.join(argv)}: {refusal}"


def test_generated_tables_are_those_of_the_result_files() -> None:
    """docs/generated/ and the README's headline are what `make docs-results` makes from the
    result files now (a changed result file without a re-render fails here)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("results", REPO / "docs/scripts/results.py")
    results = importlib.util.module_from_spec(spec)
    sys.modules["results"] = results  # dataclasses look their module up there
    try:
        spec.loader.exec_module(results)
    finally:
        del sys.modules["results"]
    for name, make in results.renderers().items():
        path = REPO / "docs" / "generated" / f"{name}.md"
        assert path.exists(), f"{path.relative_to(REPO)} missing: run make docs-results"
        assert make() in path.read_text(), f"{path.relative_to(REPO)} is stale: make docs-results"
    headline = results.renderers()[results.HEADLINE]()
    readme = (REPO / "README.md").read_text()
    assert f"{results.START}\n{headline}\n{results.END}" in readme, "README headline is stale"


def test_the_defaults_table_page_lists_every_entry(tmp_path: Path) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("dt", REPO / "docs/hooks/defaults_table.py")
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    table = tmp_path / "defaults.yaml"
    table.write_text(
        "ppo:\n  base: {n_games: 8, hyperparams: {n_steps: 64}}\n"
        "  scenarios:\n    iso:\n      3: {aids: null}\n      '5-9': {eval: {every: 100}}\n"
        "sac:\n  base: {}\n"
    )
    assert hook.defaults_markdown(table).splitlines()[2:] == [
        "| ppo | base | `n_games=8`<br>`hyperparams.n_steps=64` |",
        "| ppo | iso, K 3 | `aids=null` |",
        "| ppo | iso, K 5-9 | `eval.every=100` |",
        "| sac | base | - |",
    ]
    page = hook.on_page_markdown("a\n<!-- defaults-table -->\nb")
    assert page.startswith("a\n| algorithm | applies to | settings |") and page.endswith("\nb")


#: The site's text column at a 1,400 px window (the narrowest, in a tab or an admonition), a
#: column's least width (Material's 5rem), a cell's padding and a character of table text, in px.
PAGE_WIDTH, MIN_COLUMN, PADDING, CHAR = 851, 100, 24, 7.4
SITE_TABLES = [p for p in PAGES if "data" not in p.relative_to(REPO).parts
               and not (p.name == "report.md" and p.parent.name.startswith("sweep_"))]  # fmt: skip


def table_widths(text: str) -> list[tuple[int, float]]:
    """Each Markdown table of ``text``: its first line and its least width in px, the sum of its
    columns' least widths. A column is as wide as its longest word of plain text (a code span
    breaks anywhere on the site, a word only at a space), and never under :data:`MIN_COLUMN`."""
    lines, out, i = text.splitlines(), [], 0
    rule = re.compile(r"^\s*\|?\s*:?-{3,}")
    while i < len(lines):
        if not (
            lines[i].lstrip().startswith("|") and i + 1 < len(lines) and rule.match(lines[i + 1])
        ):
            i += 1
            continue
        j = i
        while j < len(lines) and lines[j].lstrip().startswith("|"):
            j += 1
        rows = [re.split(r"(?<!\\)\|", line.strip().strip("|")) for line in lines[i:j]]
        longest: dict[int, int] = {}
        for row in rows[:1] + rows[2:]:
            for c, cell in enumerate(row):
                plain = re.sub(
                    r"`[^`]*`|<[^>]+>", " ", re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", cell)
                )
                longest[c] = max([longest.get(c, 0), *map(len, plain.split())])
        out.append((i + 1, sum(max(MIN_COLUMN, CHAR * n + PADDING) for n in longest.values())))
        i = j
    return out


def test_table_width_estimate() -> None:
    """By hand: 3 columns of short words are 3 x 100 px; a 43-character word is 43 x 7.4 + 24."""
    table = "| a | b | c |\n|---|---|---|\n| 1 | `a_very_long_code_span_that_breaks` | x |\n"
    assert table_widths(table) == [(1, 300)]
    wide = "| a | b |\n|---|---|\n| 1 | docs/data/harness_demo/ppo_tiny_iso_K3.zip+ |\n"
    assert table_widths(wide) == [(1, pytest.approx(100 + 43 * 7.4 + 24))]


@pytest.mark.parametrize("page", SITE_TABLES, ids=lambda p: str(p.relative_to(REPO)))
def test_no_table_is_wider_than_the_page(page: Path) -> None:
    """At 1,400 px a table wider than the text column scrolls sideways: split it (results.py's
    split_wide_tables), or shorten its words; the tables the build's hooks make included."""
    import importlib.util

    text = page.read_text()
    for hook in ("defaults_table", "module_table"):  # the tables the build makes (settings, ...)
        spec = importlib.util.spec_from_file_location(hook, REPO / f"docs/hooks/{hook}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        text = module.on_page_markdown(text)
    wide = [(line, round(w)) for line, w in table_widths(text) if w > PAGE_WIDTH]
    assert not wide, f"{page.relative_to(REPO)}: tables (line, px) over {PAGE_WIDTH} px: {wide}"
