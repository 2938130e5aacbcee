"""The default ``relay-eval`` run still gives the per-state results it gave before the package's
layers were moved, on any machine.

The fixture ``tests/fixtures/default_eval_results.csv.gz`` holds the run's 4,000 rows (baseline,
first 1,000 fixed states of K = 3, four scenarios). They were written on an x86-64 machine with
AVX2 and no AVX-512 (numpy 2.4.6, OpenBLAS); their sorted lines hash to the sha256 the commit
before the move gives on such a machine. The rows are compared per (scenario, idx), never as
bytes or hashes: another CPU or numpy build computes the last bits of cos, sin, sqrt, exp and log10
differently.

* ``idx``, ``K``, ``policy``, ``success`` and ``T_del`` must be equal;
* ``V`` and ``D_tot`` within relative :data:`REL_TOL_PATH` = 1e-6, ``budget`` and ``R`` within
  relative :data:`REL_TOL_EXACT` = 1e-12.

Where these come from (``python benchmarks/numeric_sensitivity.py``): moving every float of every
initial state by one ulp, up or down, moves ``V`` by at most 1.2e-8 and ``D_tot`` by at most
3.7e-8 relative (the baseline's flight targets are computed through square roots of differences
that can be near zero, which turns a 1e-16 change into a 1e-8 one), ``budget`` by 3.9e-16 and ``R``
by 2.2e-16, and changes ``success`` or ``T_del`` in none of the 8,000 episodes. The tolerances keep
a margin of 25 over that; a discrete field that flips at a numerical boundary (a link that holds by
1e-15) is allowed in at most :data:`MAX_DISCRETE_FLIPS` = 4 of the 4,000 states (0.1 %; none
was measured), and the test names every such state and the difference; more fail the test.

Tried here under other numeric paths, all giving rows byte-identical to the fixture (so the
comparison passed exactly): the native AVX2 path (numpy's ``X86_V3`` found, ``X86_V4`` and the
AVX-512 groups not found), ``NPY_DISABLE_CPU_FEATURES=X86_V3`` (baseline ``X86_V2`` only),
``OPENBLAS_CORETYPE=Prescott``, ``OPENBLAS_CORETYPE=Sandybridge``, and
``NPY_DISABLE_CPU_FEATURES=X86_V3 OPENBLAS_CORETYPE=Prescott`` together.
"""

from __future__ import annotations

import csv
import gzip
import io
import math
from pathlib import Path

import pytest

from relay_gym.evaluation import cli as eval_cli

FIXTURE = Path(__file__).parents[1] / "fixtures" / "default_eval_results.csv.gz"
#: Relative tolerance of V and D_tot (path lengths: see the module docstring).
REL_TOL_PATH = 1e-6
#: Relative tolerance of budget and R (closed-form in the state).
REL_TOL_EXACT = 1e-12
#: States allowed to differ in success or T_del (each is named).
MAX_DISCRETE_FLIPS = 4
EXACT_FIELDS = ("K", "policy")
DISCRETE_FIELDS = ("success", "T_del")
CLOSE_FIELDS = {"V": REL_TOL_PATH, "D_tot": REL_TOL_PATH, "budget": REL_TOL_EXACT,
                "R": REL_TOL_EXACT}  # fmt: skip


def _keyed(rows: list[dict[str, str]]) -> dict[tuple[str, int], dict[str, str]]:
    return {(r["scenario"], int(r["idx"])): r for r in rows}


def fixture_rows() -> dict[tuple[str, int], dict[str, str]]:
    with gzip.open(FIXTURE, "rt", newline="") as fh:
        return _keyed(list(csv.DictReader(fh)))


def compare_rows(
    want: dict[tuple[str, int], dict[str, str]], got: dict[tuple[str, int], dict[str, str]]
) -> tuple[list[str], list[str]]:
    """(errors, discrete flips): every difference beyond the rules of the module docstring,
    each naming its (scenario, idx), and the states whose success or T_del changed."""
    errors: list[str] = []
    flips: list[str] = []
    if set(want) != set(got):
        missing, extra = sorted(set(want) - set(got)), sorted(set(got) - set(want))
        errors.append(f"states differ: missing {missing[:5]}, unexpected {extra[:5]}")
    for key in sorted(set(want) & set(got)):
        a, b = want[key], got[key]
        where = f"{key[0]} idx {key[1]}"
        for f in EXACT_FIELDS:
            if a[f] != b[f]:
                errors.append(f"{where}: {f} {a[f]!r} != {b[f]!r}")
        changed = [f for f in DISCRETE_FIELDS if int(a[f]) != int(b[f])]
        if changed:
            what = ", ".join(f"{f} {a[f]} -> {b[f]}" for f in changed)
            flips.append(f"{where}: {what} (V {a['V']} -> {b['V']})")
            continue
        for f, rel in CLOSE_FIELDS.items():
            x, y = float(a[f]), float(b[f])
            if not math.isclose(x, y, rel_tol=rel, abs_tol=1e-12):
                errors.append(f"{where}: {f} {x!r} vs {y!r} (relative {abs(x - y) / abs(x):.1e})")
    if len(flips) > MAX_DISCRETE_FLIPS:
        errors.append(f"{len(flips)} states changed success or T_del (at most "
                      f"{MAX_DISCRETE_FLIPS} allowed): " + "; ".join(flips))  # fmt: skip
    return errors, flips


def test_default_run_results_unchanged(tmp_path: Path) -> None:
    out = tmp_path / "default"
    assert eval_cli.main(["--out", str(out), "--no-progress"]) == 0
    with open(out / "results.csv", newline="") as fh:
        got = _keyed(list(csv.DictReader(fh)))
    want = fixture_rows()
    assert len(want) == 4000  # 1,000 states x 4 scenarios
    errors, flips = compare_rows(want, got)
    for line in flips:
        print(f"allowed discrete change at a numerical boundary: {line}")
    assert not errors, "\n".join(errors[:20])


# ---------------------------------------------------------------------------- the comparison
def _row(scenario: str, idx: int, **fields: str) -> dict[str, str]:
    row = {"idx": str(idx), "K": "3", "scenario": scenario, "policy": "baseline",
           "R": "4.0", "success": "1", "T_del": "12", "D_tot": "5.0", "V": "1.5",
           "budget": "2.0"}  # fmt: skip
    row.update(fields)
    return row


def _one(**fields: str) -> tuple[dict, dict]:
    want = _keyed([_row("iso", 0)])
    return want, _keyed([_row("iso", 0, **fields)])


def test_comparison_accepts_last_bit_differences() -> None:
    # V 1.5 -> 1.5 * (1 + 5e-7): inside 1e-6; budget 2 -> 2 * (1 + 5e-13): inside 1e-12
    errors, flips = compare_rows(*_one(V=repr(1.5 * (1 + 5e-7)), budget=repr(2.0 * (1 + 5e-13))))
    assert errors == [] and flips == []


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"V": repr(1.5 * (1 + 3e-6))}, "iso idx 0: V"),
        ({"D_tot": "5.00001"}, "iso idx 0: D_tot"),
        ({"budget": repr(2.0 * (1 + 1e-11))}, "iso idx 0: budget"),
        ({"R": "4.000000001"}, "iso idx 0: R"),
        ({"policy": "planner"}, "iso idx 0: policy"),
    ],
)
def test_comparison_names_the_state_of_a_difference(fields: dict, message: str) -> None:
    errors, _ = compare_rows(*_one(**fields))
    assert len(errors) == 1 and errors[0].startswith(message)


def test_comparison_allows_few_named_discrete_flips_and_no_more() -> None:
    want = _keyed([_row("dir", i) for i in range(10)])
    four = _keyed([_row("dir", i, T_del="13" if i < 4 else "12") for i in range(10)])
    errors, flips = compare_rows(want, four)
    assert errors == [] and len(flips) == 4
    assert flips[0].startswith("dir idx 0: T_del 12 -> 13")
    five = _keyed([_row("dir", i, success="0" if i < 5 else "1") for i in range(10)])
    errors, flips = compare_rows(want, five)
    assert len(flips) == 5 and len(errors) == 1 and "5 states changed" in errors[0]


def test_comparison_reports_missing_states() -> None:
    want = _keyed([_row("iso", 0), _row("iso", 1)])
    errors, _ = compare_rows(want, _keyed([_row("iso", 0)]))
    assert errors and "missing [('iso', 1)]" in errors[0]


def test_fixture_holds_the_default_run() -> None:
    rows = fixture_rows()
    assert sorted({s for s, _ in rows}) == ["dir", "dir-jam", "iso", "iso-jam"]
    assert {i for _, i in rows} == set(range(1000))
    # the baseline always delivers (the paper's claim, SPEC.md)
    assert all(r["success"] == "1" and r["policy"] == "baseline" for r in rows.values())
    with gzip.open(FIXTURE, "rt") as fh:
        header = io.StringIO(fh.read()).readline().strip()
    assert header == "idx,K,scenario,policy,R,success,T_del,D_tot,V,budget"
