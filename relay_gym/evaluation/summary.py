"""The summary of a run: the rows of :func:`relay_gym.evaluation.paired.summarize_paired` (one per
(scenario, K, policy)) written as CSV and printed as a text or Markdown table."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path


# ---------------------------------------------------------------------- paired summaries
def write_paired_summary(path: str | os.PathLike, rows: list[dict]) -> None:
    """Write :func:`relay_gym.evaluation.paired.summarize_paired` rows to ``path`` (CSV, header
    :func:`relay_gym.evaluation.paired.summary_columns`, floats in ``repr``, NaN as ``nan``);
    replaces the file in one step."""
    from relay_gym.evaluation.paired import summary_columns
    from relay_gym.models.atomic import write_atomically

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=summary_columns(), lineterminator="\n")
            writer.writeheader()
            for row in rows:
                writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})

    write_atomically(path, write)


def _num(x: float, digits: int, sign: bool = False) -> str:
    if math.isnan(x):
        return "-"
    return f"{x:+.{digits}f}" if sign else f"{x:.{digits}f}"


def _ci(row: dict, col: str, digits: int, scale: float = 1.0, sign: bool = False) -> str:
    """``estimate [lo, hi]`` of ``col`` (``-`` when NaN)."""
    est, lo, hi = (scale * row[c] for c in (col, f"{col}_lo", f"{col}_hi"))
    if math.isnan(est):
        return "-"
    return f"{_num(est, digits, sign)} [{_num(lo, digits, sign)}, {_num(hi, digits, sign)}]"


#: The columns of the printed summary: (header, cell of a paired summary row).
_PAIRED_VIEW = (
    ("scenario", lambda r: r["scenario"]),
    ("K", lambda r: str(r["K"])),
    ("policy", lambda r: r["policy"]),
    ("n", lambda r: str(r["n"])),
    ("success % [95% CI]", lambda r: _ci(r, "success_rate", 1, 100.0)),
    ("V mean [95% CI]", lambda r: _ci(r, "V_mean", 3)),
    ("V IQM", lambda r: _num(r["V_iqm"], 3)),
    ("T_del mean (succ.)", lambda r: _num(r["T_del_mean"], 1)),
    ("D_tot mean", lambda r: _num(r["D_tot_mean"], 2)),
    ("dV mean [95% CI]", lambda r: _ci(r, "dV_mean", 3, sign=True)),
    ("beats baseline %", lambda r: _num(100 * r["win_share"], 1)),
)


def _view(rows: list[dict]) -> tuple:
    """The printed columns: with ``recipe`` after ``policy`` when a row has one (a model's:
    from scratch, warm start from EXPERT, unknown)."""
    if not any(r.get("recipe") for r in rows):
        return _PAIRED_VIEW
    recipe = ("recipe", lambda r: r.get("recipe") or "-")
    return (*_PAIRED_VIEW[:3], recipe, *_PAIRED_VIEW[3:])


def format_paired_table(rows: list[dict]) -> str:
    """A readable subset of the paired summary columns as an aligned text table (success and
    win shares in %, intervals in brackets, ``-`` where undefined)."""
    view = _view(rows)
    head = [h for h, _ in view]
    body = [[cell(r) for _, cell in view] for r in rows]
    widths = [max(len(c) for c in col) for col in zip(head, *body, strict=True)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(line, widths, strict=True)) for line in
             [head, ["-" * w for w in widths], *body]]  # fmt: skip
    return "\n".join(lines)


def format_paired_markdown(rows: list[dict]) -> str:
    """The columns of :func:`format_paired_table` as a Markdown table (for READMEs)."""
    view = _view(rows)
    lines = ["| " + " | ".join(h for h, _ in view) + " |", "|" + "---|" * len(view)]
    lines += ["| " + " | ".join(cell(r) for _, cell in view) + " |" for r in rows]
    return "\n".join(lines)
