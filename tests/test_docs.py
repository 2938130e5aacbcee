"""The README and the docs pages as a user copies from them.

* every ``python`` block runs (in a scratch folder that sees the repository's ``models/``);
* every ``relay-eval`` / ``relay-train`` / ``relay-sweep`` line of a ``bash`` block parses with
  the real argument parsers, and a ``relay-eval`` run whose policies and state files are in the
  repository passes the harness's pre-flight checks (the jobs are planned and every policy is
  built and checked on a few states) before anything would be written;
* the README stays at most 250 lines, and no page points into the project's private folders.

A page can shorten a long block for this test with HTML comments just above its fence (invisible
on the site): ``<!-- docs-test: replace OLD => NEW -->`` (applied before running) or
``<!-- docs-test: skip -->`` (the block is compiled, not run).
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
PYTHON = [b for b in ALL if b.lang == "python"]
BASH = [b for b in ALL if b.lang == "bash"]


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


#: Pages written for a newcomer: no words of the project's tracker or of the machine it runs on.
NEWCOMER_PAGES = [REPO / "README.md"] + [
    REPO / "docs" / p
    for p in ("index.md", "getting-started.md", "game.md", "relay-train.md", "evaluation.md",
              "baseline.md", "planner.md", "results.md", "benchmarks.md", "api.md", "cli.md",
              "layout.md", "about.md", "views/gymnasium.md", "views/pettingzoo.md",
              "views/sb3.md", "views/torchrl.md", "views/rendering.md")
]  # fmt: skip


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_no_links_outside_the_repository(page: Path) -> None:
    assert "../shared" not in page.read_text(), f"{page.relative_to(REPO)}: a link into ../shared"


@pytest.mark.parametrize("page", NEWCOMER_PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_no_tracker_or_machine_words(page: Path) -> None:
    text = page.read_text()
    for bad in ("SPEC.md", "this machine", "load average", "engineer"):
        assert bad not in text, f"{page.relative_to(REPO)}: {bad!r}"
    assert not re.search(r"\bissue \d+", text), f"{page.relative_to(REPO)}: an issue number"


@pytest.fixture
def scratch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    (tmp_path / "models").symlink_to(REPO / "models")
    (tmp_path / "train").symlink_to(REPO / "train")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path


@pytest.mark.parametrize("block", PYTHON, ids=lambda b: b.name)
def test_python_block_runs(block: Block, scratch: Path) -> None:
    code = block.code
    for old, new in block.replace:
        code = code.replace(old, new)
    compiled = compile(code, block.name, "exec")
    if not block.skip:
        exec(compiled, {"__name__": "__docs__"})


def _parser(argv: list[str]):  # noqa: ANN202 - an ArgumentParser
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
    if argv[0] == "relay-eval" and argv[1:2] != ["plot"]:
        from relay_gym.evaluation.cli import check_args

        args.argv = rest
        check_args(parser, args)
        _preflight(args)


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
