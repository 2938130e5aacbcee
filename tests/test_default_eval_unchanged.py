"""The default ``relay-eval`` run gives the same per-state results as before the package's layers
were moved (issue 8): the sha256 of its results.csv lines, sorted, was computed on the commit
before the move and is kept in ``tests/fixtures/default_eval_results_sorted.sha256``."""

from __future__ import annotations

import hashlib
from pathlib import Path

from relay_gym.evaluation import cli as eval_cli

FIXTURE = Path(__file__).parent / "fixtures" / "default_eval_results_sorted.sha256"


def test_default_run_results_unchanged(tmp_path: Path) -> None:
    out = tmp_path / "default"
    assert eval_cli.main(["--out", str(out), "--no-progress"]) == 0
    lines = (out / "results.csv").read_text().splitlines(keepends=True)
    assert len(lines) == 4001  # header + 1,000 states x 4 scenarios
    digest = hashlib.sha256("".join(sorted(lines)).encode()).hexdigest()
    assert digest == FIXTURE.read_text().strip()
