"""The README and the docs pages as a user copies from them.

* every ``python`` block runs (in a scratch folder that sees the repository's ``models/``,
  ``train/`` and ``docs/``);
* every ``relay-eval`` / ``relay-train`` / ``relay-sweep`` line of a ``bash`` block parses with
  the real argument parsers, and a ``relay-eval`` run whose policies and state files are in the
  repository passes the harness's pre-flight checks (the jobs are planned and every policy is
  built and checked on a few states) before anything would be written;
* every ``relay-train`` line (but ``--resume``) goes through relay-train's own checks, settings
  resolved and the framework's check passed, up to where training would start;
* a ``bash`` block marked ``run`` is executed as printed (after its replacements: small budgets),
  and any other ``bash`` block holds only commands that parse, or is marked a usage pattern;
* the navigation lists only pages that exist, and the build fails on a missing one;
* no page is over 2,000 words, the hand-written pages hold under 20,000 in all, the README stays
  at most 250 lines, and no page points outside the repository or speaks of the machine the
  project was built on.

A page marks its blocks with HTML comments just above the fence (invisible on the site):
``<!-- docs-test: replace OLD => NEW -->`` (applied before running), ``<!-- docs-test: skip -->``
(a usage pattern: a python block is compiled, not run; a bash block is neither parsed nor run),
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
    skip: bool = False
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
            if what == "skip":
                block.skip = True
            elif what == "run":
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
BASH = [b for b in ALL if b.lang == "bash" and not b.skip]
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
    if not block.skip:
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
    if any(_PLACEHOLDER.match(w) for w in argv[1:]):
        pytest.skip(f"{block.name}: a usage pattern with placeholders, not a command")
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


#: Commands a ``run`` block may use besides the project's own (to show what was written).
SHELL_COMMANDS = ("ls", "cat", "head")


@pytest.mark.parametrize("block", BASH, ids=lambda b: b.name)
def test_every_bash_command_is_tested(block: Block) -> None:
    """A bash block is run, or holds only commands whose lines the parsers check; anything else
    (installs, TensorBoard, Ray, Slurm) is marked as a usage pattern."""
    if "generated" in block.page.relative_to(REPO).parts:
        pytest.skip("the commands of docs/scripts/results.py's registry, which its run executes")
    allowed = COMMANDS + (SHELL_COMMANDS if block.run else ())
    others = sorted({argv[0] for argv in command_lines(block.code) if argv[0] not in allowed})
    assert not others, f"{block.name}: {others} neither run nor parsed: mark the block run or skip"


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
