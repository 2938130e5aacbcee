"""The result tables of the README and the docs site, made from result files.

    python docs/scripts/results.py render          # = make docs-results: tables from docs/data/
    python docs/scripts/results.py run NAME [...]  # re-run NAME's commands, refresh docs/data/NAME
                                                   # (NAME: a table, models, planner or budget)
    python docs/scripts/results.py list            # the tables

``render`` reads only files: the ``summary.csv`` and ``run.json`` that ``relay-eval`` wrote
(copied into ``docs/data/<name>/``), ``models/models.csv`` with the models' summaries
(``docs/data/models/<seed>/<model>.csv``), the planner's summaries on the same states (the
teacher of the models warm-started from it: ``docs/data/planner/<seed>/summary.csv``), and the
benchmark records under
``docs/data/transcribed/`` (each with its command, machine and load, commit and date). It writes one
Markdown snippet per table into ``docs/generated/`` (the pages include them) and the README's
headline table between its ``<!-- results:headline -->`` markers. The commands printed above each
table are the ones of this file's registry, which ``run`` executes (``relay-eval`` with
``--no-progress`` added; that flag changes no result).

``run`` plays the evaluations again (from seconds for ``default_eval`` to minutes for
``paper_grid`` and ``models``); the benchmark records are re-made by running their command on an
idle machine and writing its printed table into the record.
"""

from __future__ import annotations

import csv
import json
import math
import os
import shlex
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from relay_gym.evaluation.paper_results import PAPER_BASELINE, PAPER_RESULTS
from relay_gym.models.envelope import FROM_SCRATCH, recipe_label

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "docs" / "data"
GENERATED = REPO / "docs" / "generated"
README = REPO / "README.md"
FIXED_SEED = 20250101
HELD_OUT_SEED = 777
#: The paper's reference data (its first 500 states of K = 3 and its reported baseline figures).
REFERENCE = Path(os.environ.get("RELAY_GYM_REFERENCE", REPO.parent / "shared" / "reference"))


# ---------------------------------------------------------------------------- the registry
@dataclass
class EvalTable:
    """A table made from one relay-eval run folder's summary.csv."""

    commands: list[str]
    folder: str  #: the run folder the commands write
    title: str
    policies: list[str] | None = None  #: rows to show (all if None)
    extra: list[str] = field(default_factory=list)  #: other files of the folder to keep


EVAL_TABLES: dict[str, EvalTable] = {
    "default_eval": EvalTable(
        ["relay-eval"],
        "eval/out/seed20250101_h1.5_table",
        "The baseline on the first 1,000 fixed states of K = 3 (relay-eval with no arguments)",
    ),
    "harness_demo": EvalTable(
        [
            "relay-eval --policy baseline passive random "
            "docs/data/harness_demo/ppo_tiny_iso_K3.zip --scenario iso "
            "--agents 3 --n-states 1000 --fallback baseline --out eval/out/harness_demo"
        ],
        "eval/out/harness_demo",
        "Registered policies, a tiny PPO model and the fallback (iso, K = 3, 1,000 states)",
    ),  # fmt: skip
    "paper_grid": EvalTable(
        [
            "relay-eval --policy baseline --scenario all --agents 1 3 5 7 9 --n-states 10000 "
            "--out eval/out/paper_grid"
        ],
        "eval/out/paper_grid",
        "The baseline on the paper's grid (10,000 fixed states per K, C_time = 1.5)",
    ),  # fmt: skip
    "reference500": EvalTable(
        [
            "relay-eval --policy baseline --scenario iso --states "
            "$RELAY_GYM_REFERENCE/states_K3_first500.csv --out eval/out/reference500"
        ],
        "eval/out/reference500",
        "The baseline on the paper's 500 reference states (K = 3, iso)",
    ),  # fmt: skip
}

#: The iso team-size-invariant model (models/models.csv), a column of the headline table.
SET_ISO = "set_iso.set.pt"
SCRATCH_SET_ISO = "mappo_set_iso.set.pt"  # one set-mappo model from scratch, its best model
MODELS_COMMANDS = {
    FIXED_SEED: ["python train/models_table.py"],
    HELD_OUT_SEED: [f"python train/models_table.py --seed {HELD_OUT_SEED}"],
}
#: The planner on the models' states (the teacher beside every model warm-started from it).
PLANNER_COMMANDS = {
    seed: [f"relay-eval --policy planner --scenario all --agents 1 3 5 7 9 12 15 20 "
           f"--n-states 1000 --seed {seed} --out eval/out/planner/{seed}"]
    for seed in (FIXED_SEED, HELD_OUT_SEED)
}  # fmt: skip
REDUCED_COMMANDS = [
    "relay-sweep train/grids/reduced_iso.yaml --max-concurrent 2",
    "relay-sweep report runs/reduced_iso --report-dir docs/sweep_reduced_iso",
]
BUDGET_COMMAND = "python -m relay_gym.baseline.budget_plot --out docs/figures/budget_vs_R.png"


# ---------------------------------------------------------------------------- reading
def _number(text: str) -> object:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def read_summary(path: Path) -> list[dict]:
    """The rows of a relay-eval summary.csv, numbers as numbers."""
    with open(path, newline="") as fh:
        return [{k: _number(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def read_models() -> list[dict[str, str]]:
    with open(REPO / "models" / "models.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _ci(row: dict, col: str, digits: int, scale: float = 1.0, sign: bool = False) -> str:
    fmt = f"{{:{'+' if sign else ''}.{digits}f}}"
    est, lo, hi = (scale * float(row[c]) for c in (col, f"{col}_lo", f"{col}_hi"))
    if math.isnan(est):
        return "-"
    return f"{fmt.format(est)} [{fmt.format(lo)}, {fmt.format(hi)}]"


def _f(x: object, digits: int) -> str:
    x = float(x)  # type: ignore[arg-type]
    return "-" if math.isnan(x) else f"{x:.{digits}f}"


def _md(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def _wrapped(command: str, width: int = 92) -> str:
    """``command`` on continuation lines of at most ``width`` characters (a one-line command
    wider than the page scrolls sideways), an option kept with its values where they fit; one
    with quotes stays as it is."""
    if len(command) <= width or "'" in command or '"' in command:
        return command
    groups: list[list[str]] = []
    for word in command.split():
        if word.startswith("-") or not groups:
            groups.append([word])
        else:
            groups[-1].append(word)
    lines = [""]
    for group in groups:
        fits = len(lines[-1]) + len(" ".join(group)) + 3 <= width
        for word in group if fits or len(" ".join(group)) + 7 > width else ["", *group]:
            if not word or (lines[-1].strip() and len(lines[-1]) + len(word) + 3 > width):
                lines.append("   ")
            if word:
                lines[-1] += f" {word}" if lines[-1] else word
    return " \\\n".join(lines)


def _commands_block(commands: list[str]) -> str:
    return "```bash\n" + "\n".join(map(_wrapped, commands)) + "\n```"


def _run_note(folder: Path) -> str:
    run = json.loads((folder / "run.json").read_text()) if (folder / "run.json").exists() else {}
    times = [r.get("time", "") for r in run.get("requests", [])]
    when = f", written {times[-1][:10]}" if times else ""
    return f"Data: `{folder.relative_to(REPO)}/summary.csv`{when}."


# ---------------------------------------------------------------------------- rendering
def render_eval(name: str) -> str:
    from relay_gym.evaluation.summary import format_paired_markdown

    t = EVAL_TABLES[name]
    rows = read_summary(DATA / name / "summary.csv")
    if t.policies:
        rows = [r for r in rows if r["policy"] in t.policies]
    # A model's file name, not its path (the command above has it): a path is one unbreakable
    # word that widens the table past the page.
    rows = [{**r, "policy": r["policy"].rsplit("/", 1)[-1]} for r in rows]
    return "\n\n".join(
        [_commands_block(t.commands), format_paired_markdown(rows), _run_note(DATA / name)]
    )


def model_agents(m: dict[str, str]) -> list[int]:
    """The K a models.csv row is evaluated at (train/models_table.py's ``eval_agents``)."""
    return [int(k) for k in ((m.get("eval_K") or "").split() or [m["K"]])]


def teacher(m: dict[str, str]) -> str | None:
    """The policy a models.csv row imitated before its own training (``planner``,
    ``baseline``), from its ``recipe``; None for a model trained from scratch."""
    how = m.get("recipe") or FROM_SCRATCH
    return None if how == FROM_SCRATCH else how.rsplit(" ", 1)[-1]


def planner_summary(seed: int) -> dict[tuple[str, int], dict]:
    """The planner's summary rows by (scenario, K) on the seed's first 1,000 states ({} where
    ``docs/data/planner/<seed>/summary.csv`` is missing)."""
    path = DATA / "planner" / str(seed) / "summary.csv"
    if not path.exists():
        return {}
    rows = read_summary(path)
    return {(r["scenario"], int(r["K"])): r for r in rows if r["policy"] == "planner"}


def _v_success(row: dict | None) -> str:
    """``V (success %)`` of a summary row, ``-`` for none."""
    if row is None:
        return "-"
    return f"{float(row['V_mean']):.3f} ({100 * float(row['success_rate']):.1f} %)"


def teacher_cell(m: dict[str, str], K: int, seed: int, own: dict) -> str:
    """The teacher of a warm-started model on the same states at the same K: ``NAME: V
    (success %)`` (the baseline's from the model's own summary, the planner's from its
    summary file; ``NAME: -`` where there is none)."""
    name = teacher(m)
    if name == "baseline":
        return f"baseline: {_v_success(own.get((K, 'baseline')))}"
    return f"{name}: {_v_success(planner_summary(seed).get((m['scenario'], K)))}"


def _model_summaries(seed: int) -> dict[str, dict[tuple[int, str], dict]]:
    """Per model file, its summary rows by (K, policy)."""
    out = {}
    for m in read_models():
        path = DATA / "models" / str(seed) / (Path(m["file"]).stem + ".csv")
        if path.exists():
            out[m["file"]] = {(int(r["K"]), r["policy"]): r for r in read_summary(path)}
    if not out:
        raise FileNotFoundError(2, "no model summaries", str(DATA / "models" / str(seed)))
    return out


def render_models(seed: int) -> str:
    """Every shipped model against the baseline (models_table.py's columns), one row per K it
    is played at: the models trained from scratch, then the warm-started ones with their
    teacher's V and success on the same states, then the baseline's own rows; then the
    details and the fallback (tables that each fit the page)."""
    head = ["model", "scenario", "K", "success %", "V mean [95% CI]", "dV vs baseline [95% CI]",
            "beats baseline %"]  # fmt: skip
    detail_head = ["model", "K", "V IQM [95% CI]", "T_del (succ.)", "D_tot",
                   "success % +fallback", "V mean +fallback", "dV +fallback"]  # fmt: skip
    summaries = _model_summaries(seed)
    scratch, warm, details, baselines = [], [], [], {}
    for m in read_models():
        if m["file"] not in summaries:
            continue
        s = summaries[m["file"]]
        label = f"models/{m['file']}"
        name = f"`{m['file']}`"
        for K in model_agents(m):
            own, fb = s[(K, label)], s[(K, f"{label}+fallback")]
            baselines[(m["scenario"], K)] = s[(K, "baseline")]
            row = [
                f"{name} ({m['algorithm']})", m["scenario"], str(K),
                _ci(own, "success_rate", 1, 100.0), _ci(own, "V_mean", 3),
                _ci(own, "dV_mean", 3, sign=True), _f(100 * own["win_share"], 1),
            ]  # fmt: skip
            if teacher(m) is None:
                scratch.append(row)
            else:
                warm.append([*row, teacher_cell(m, K, seed, s)])
            details.append([
                name, str(K), _ci(own, "V_iqm", 3), _f(own["T_del_mean"], 1),
                _f(own["D_tot_mean"], 2), _f(100 * fb["success_rate"], 1), _f(fb["V_mean"], 3),
                _ci(fb, "dV_mean", 3, sign=True),
            ])  # fmt: skip
    references = []
    for (scenario, K), b in sorted(baselines.items()):
        references.append(["baseline", scenario, str(K), _ci(b, "success_rate", 1, 100.0),
                           _ci(b, "V_mean", 3)])  # fmt: skip
        details.append([f"baseline ({scenario})", str(K), _ci(b, "V_iqm", 3),
                        _f(b["T_del_mean"], 1), _f(b["D_tot_mean"], 2), "", "", ""])  # fmt: skip
    note = (
        f"Data: `docs/data/models/{seed}/<model>.csv` (the summary.csv of each model's "
        f"relay-eval folder), `docs/data/planner/{seed}/summary.csv` (the planner on the same "
        "states; `planner: -` where it was not played) and `models/models.csv` "
        "(each model's `recipe`). T_del in steps (delivered "
        "episodes), D_tot in R_com; +fallback: the baseline takes over where the model would "
        "fail."
    )
    parts = [_commands_block(MODELS_COMMANDS[seed])]
    if scratch:
        parts += ["**The learner alone (from scratch):**", _md(head, scratch)]
    if warm:
        parts += ["**Warm-started** (imitated its teacher before its own training; the teacher's "
                  "V (success) on the same states beside it):",
                  _md([*head, "teacher: V (success)"], warm)]  # fmt: skip
    parts += ["**The baseline** on the same states:",
              _md(head[:5], references), "Details and the fallback:", _md(detail_head, details),
              note]  # fmt: skip
    return "\n\n".join(parts)


def _iso_model(algorithm: str, K: int, recipe: str) -> str | None:
    """The file of the shipped isotropic ``algorithm`` model of team size K trained with
    ``recipe`` (models.csv), None if there is none."""
    return next((m["file"] for m in read_models()
                 if m["algorithm"] == algorithm and m["scenario"] == "iso" and m["K"] == str(K)
                 and (m.get("recipe") or FROM_SCRATCH) == recipe), None)  # fmt: skip


def render_paper_side_by_side() -> str:
    """V (success) of ours on the first 1,000 fixed states next to the paper's means: the
    learners alone, then the models warm-started from the planner beside the planner."""
    s = _model_summaries(FIXED_SEED)
    planner = planner_summary(FIXED_SEED)
    from_planner = recipe_label("planner")

    def ours(algorithm: str, K: int, recipe: str = FROM_SCRATCH) -> str:
        f = _iso_model(algorithm, K, recipe)
        return _v_success(s.get(f, {}).get((K, f"models/{f}")))

    def base(K: int) -> str:
        iso = [v for f, v in s.items() if f.endswith(f"iso_K{K}.pt") or f == SET_ISO]
        return _v_success(next((v[(K, "baseline")] for v in iso if (K, "baseline") in v), None))

    def one_for_all(K: int, file: str = SET_ISO) -> str:  # a team-size-invariant model
        return _v_success(s.get(file, {}).get((K, f"models/{file}")))

    scratch_head = ["K", "paper: baseline", "paper: MAPPO", "paper: MADDPG", "ours: baseline",
                    "ours: MAPPO", "ours: MADDPG",
                    "ours: one set-mappo model for every K"]  # fmt: skip
    warm_head = ["K", "ours: baseline", "teacher: the planner", "PPO, planner warm start",
                 "MAPPO, planner warm start",
                 "one set model for every K (planner warm start)"]  # fmt: skip
    scratch, warm = [], []
    for K in (1, 3, 5, 7, 9):
        v, succ = PAPER_RESULTS["iso"]["MAPPO"][K]
        scratch.append([str(K), f"{PAPER_BASELINE['iso'][K]:.3f}", f"{v:.3f} ({succ} %)",
                        f"{PAPER_RESULTS['iso']['MADDPG'][K][0]:.3f}", base(K),
                        ours("mappo", K), ours("maddpg", K),
                        one_for_all(K, SCRATCH_SET_ISO)])  # fmt: skip
        warm.append([str(K), base(K), _v_success(planner.get(("iso", K))),
                     ours("ppo", K, from_planner), ours("mappo", K, from_planner),
                     one_for_all(K)])  # fmt: skip
    note = ("Ours: the first 1,000 fixed evaluation states, episodes executed in the engine, "
            "C_time = 1.5, no fallback (from `docs/data/models/` and `docs/data/planner/`); the "
            "paper's: its own 10,000 states per K, its baseline figures being its planner's "
            "bookkeeping; `-`: no such model shipped (or not yet evaluated). The second "
            "table's models imitated the planner before their own training: they are not "
            "from-scratch results, and their teacher's figures stand beside them.")  # fmt: skip
    return (
        "**The learner alone (from scratch)**, V (success):\n\n"
        + _md(scratch_head, scratch)
        + "\n\n**Warm-started from the planner**, V (success):\n\n"
        + _md(warm_head, warm)
        + "\n\n"
        + note
    )


def render_training_cost() -> str:
    rows = []
    for m in read_models():
        frames, minutes = int(m["train_steps"]), float(m["train_minutes"])
        rate = f"{frames / (60 * minutes):,.0f}" if minutes > 0 else "-"
        how = m.get("recipe") or FROM_SCRATCH
        rows.append([f"`{m['file']}`", how, f"{frames:,}", f"{minutes:.1f}", rate])
    note = (
        "From `models/models.csv` (each row also holds the `relay-train` command); trained "
        "on 2 CPU cores with other work on them, so the minutes are upper bounds. Recipe: from "
        "scratch, or the expert the model imitated before its own training."
    )
    return _md(["model", "recipe", "frames", "minutes", "frames/s"], rows) + "\n\n" + note


def render_reference500() -> str:
    path = DATA / "reference500" / "summary.csv"
    ref_path = DATA / "reference500" / "reference_means.json"
    ours = next(r for r in read_summary(path) if r["policy"] == "baseline")
    ref = json.loads(ref_path.read_text())
    rows = [
        ["this baseline, executed in the engine", f"{float(ours['V_mean']):.4f}",
         f"{float(ours['T_del_mean']):.2f}", f"{float(ours['D_tot_mean']):.2f}"],
        ["the paper's reported baseline (planner bookkeeping)", f"{ref['V']:.4f}",
         f"{ref['T_del']:.2f}", f"{ref['D_tot']:.2f}"],
    ]  # fmt: skip
    note = (
        f"Data: `docs/data/reference500/summary.csv` and `reference_means.json` (the means of "
        f"the paper's `baseline_reported_K3_iso_nojam_first500.csv`; {ref['per_state']})."
    )
    return "\n\n".join([_commands_block(EVAL_TABLES["reference500"].commands),
                        _md(["", "mean V", "mean T_del", "mean D_tot"], rows), note])  # fmt: skip


def render_sweep_report(folder: str, commands: list[str]) -> str:
    """A relay-sweep report's ``report.csv`` (``docs/<folder>/``) as two tables that fit the
    page: success and V per (algorithm, K), then V against the baseline."""
    with open(REPO / "docs" / folder / "report.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))

    first = [
        [
            r["algorithm"],
            r["scenario"],
            r["K"],
            r["n_seeds"],
            r["n_states"],
            _ci(r, "success", 1, 100.0),
            _ci(r, "V_mean", 3),
            _ci(r, "V_iqm", 3),
        ]
        for r in rows
    ]
    second = [
        [
            r["algorithm"],
            r["scenario"],
            r["K"],
            f"{float(r['V_base']):.3f}",
            _ci(r, "V_ratio", 3),
            _ci(r, "prob_improvement", 3),
        ]
        for r in rows
    ]
    note = (
        f"Data: `docs/{folder}/report.csv`. 95 % intervals of a bootstrap over seeds and "
        "states; V IQM over seeds of each seed's mean V; P(V > baseline V): the probability "
        "that a seed's V in a state beats the baseline's there, ties counting one half."
    )
    return "\n\n".join([
        _commands_block(commands),
        _md(["algorithm", "scenario", "K", "seeds", "states", "success %", "V mean", "V IQM"],
            first),
        _md(["algorithm", "scenario", "K", "baseline V", "V / baseline V", "P(V > baseline V)"],
            second),
        note,
    ])  # fmt: skip


def _repo_relative_paths(run_json: Path) -> None:
    """Rewrite the absolute paths of a copied ``run.json`` so that the docs name no folder
    outside the repository: a path inside it becomes repository-relative, any other its name
    under ``reference/`` (the paper's files that ``RELAY_GYM_REFERENCE`` points at)."""

    def fix(value: object) -> object:
        if isinstance(value, dict):
            return {k: fix(v) for k, v in value.items()}
        if isinstance(value, list):
            return [fix(v) for v in value]
        if isinstance(value, str) and ("/" in value) and value.endswith((".csv", ".zip", ".pt")):
            path = Path(value)
            if path.is_absolute() and path.is_relative_to(REPO):
                return str(path.relative_to(REPO))
            if path.is_absolute() or value.startswith(".."):
                return f"reference/{path.name}"
        return value

    run_json.write_text(json.dumps(fix(json.loads(run_json.read_text())), indent=2) + "\n")


def render_budget_table() -> str:
    """The paper's budget table, budget(R; K) = a R^2 + b R + c, from the engine's own copy."""
    from relay_gym.core.budget import BUDGET_TABLE

    rows = [[str(K), repr(a), repr(b), repr(c)] for K, (a, b, c) in sorted(BUDGET_TABLE.items())]
    return _md(["K", "a", "b", "c"], rows) + "\n\nFrom `relay_gym.core.budget.BUDGET_TABLE`."


def render_budget() -> str:
    table = (DATA / "budget" / "comparison.md").read_text().strip()
    return _commands_block([BUDGET_COMMAND]) + "\n\n" + table


def _conditions(machine: str) -> str:
    """How a record's cores were used while it was measured, from its ``machine`` field."""
    if "nothing else" in machine or "idle" in machine:
        return "nothing else running"
    return "other work on the same cores (figures are lower bounds)"


def render_transcribed(name: str) -> str:
    d = json.loads((DATA / "transcribed" / f"{name}.json").read_text())
    parts = [_commands_block(d["commands"])] if d.get("commands") else []
    parts.append(_md(d["columns"], d["rows"]))
    note = f"; {d['note']}" if d.get("note") else ""
    parts.append(f"Hardware: 2 CPU cores, {_conditions(d['machine'])}{note}. "
                 f"Source: {d['source']}.")  # fmt: skip
    return "\n\n".join(parts)


#: The most columns a table may have before it is split (wider ones scroll sideways at 1,400 px).
MAX_COLUMNS = 8


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def split_wide_tables(text: str, keep: int = 3, group: int | None = None) -> str:
    """Every Markdown table of ``text`` with more than :data:`MAX_COLUMNS` columns as several
    tables: each repeats the first ``keep`` (key) columns and holds the next ``group`` columns
    (by default as many as make tables of at most :data:`MAX_COLUMNS`, in equal shares)."""
    lines, out, i = text.split("\n"), [], 0
    while i < len(lines):
        if not lines[i].startswith("|"):
            out.append(lines[i])
            i += 1
            continue
        j = i
        while j < len(lines) and lines[j].startswith("|"):
            j += 1
        rows = [_cells(line) for line in lines[i:j]]
        i = j
        n = len(rows[0])
        if n <= MAX_COLUMNS:
            out += ["| " + " | ".join(r) + " |" for r in rows]
            continue
        rest = n - keep
        parts = -(-rest // (MAX_COLUMNS - keep))
        size = group or -(-rest // parts)
        for start in range(keep, n, size):
            cols = list(range(keep)) + list(range(start, min(start + size, n)))
            if start > keep:
                out.append("")
            out += ["| " + " | ".join(r[c] for c in cols) + " |" for r in rows]
    return "\n".join(out)


STUDY_COMMANDS = [
    "relay-sweep train/grids/scratch_study.yaml --max-concurrent 2",
    "relay-sweep report study/scratch",
]


def render_study() -> str:
    """The from-scratch study's landed cells (``study/scratch/report/``): each cell against
    its bar (:func:`relay_gym.evaluation.paper_results.cell_target`; at a K a team-size-invariant
    policy never trained on, :func:`~relay_gym.evaluation.paper_results.zero_shot_target`),
    then what it cost."""
    from relay_gym.evaluation.paper_results import cell_target, zero_shot_target
    from relay_gym.sweep.grid import load_grid

    report = REPO / "study" / "scratch" / "report"
    if not (report / "report.csv").exists():
        return "No cell of the study has landed yet."
    algo = {a.name: a.algo for a in load_grid(REPO / "train/grids/scratch_study.yaml").algorithms}
    with open(report / "report.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    with open(report / "cells.csv", newline="") as fh:
        cells = [c for c in csv.DictReader(fh) if c["state"] == "finished"]

    results, met = [], 0
    for r in rows:
        if r["zero_shot"] == "yes":  # a K the team-size-invariant policy never trained on
            least, v_min, what = zero_shot_target(float(r["V_base"]))
        else:
            least, v_min, what = cell_target(algo[r["algorithm"]], r["scenario"], int(r["K"]),
                                             float(r["V_base"]))  # fmt: skip
        ok = float(r["success"]) * 100 >= least and float(r["V_mean"]) >= v_min
        met += ok
        K_text = r["K"] + (" (zero-shot)" if r["zero_shot"] == "yes" else "")
        learner = r["algorithm"] + (" (best model)" if r.get("played") == "best" else "")
        results.append([learner, r["scenario"], K_text, r["n_seeds"],
                        _ci(r, "success", 1, 100.0), _ci(r, "V_mean", 3),
                        f"{float(r['V_ratio']):.3f}", what, "yes" if ok else "**no**"])  # fmt: skip
    cost = [[c["algorithm"], c["scenario"], c["K"], c["seed"], f"{int(c['game_steps']):,}",
             c["train_minutes"]] for c in cells]  # fmt: skip
    note = (
        f"{met} of {len(results)} landed cells meet their bar. Data: "
        "`study/scratch/report/report.csv` and `cells.csv` (relay-sweep report over the "
        'landed cells); the first 1,000 fixed states, C_time = 1.5, no fallback. "best '
        'model": each run played by its best model on its own held-out evaluations (seed '
        "31415), its cost the whole run's. Minutes: relay-train's wall clock, two cells "
        "training at once."
    )
    return "\n\n".join([
        _commands_block(STUDY_COMMANDS),
        _md(["learner", "scenario", "K", "seeds", "success %", "V mean", "V / baseline V",
             "bar", "met"], results),
        _md(["learner", "scenario", "K", "seed", "game steps", "training minutes"], cost),
        note,
    ])  # fmt: skip


def renderers() -> dict[str, Callable[[], str]]:
    out: dict[str, Callable[[], str]] = {n: (lambda n=n: render_eval(n)) for n in EVAL_TABLES}
    out.pop("reference500")
    out.update({
        "reference500": render_reference500,
        "models": lambda: render_models(FIXED_SEED),
        "models_held_out": lambda: render_models(HELD_OUT_SEED),
        "paper_side_by_side": render_paper_side_by_side,
        "training_cost": render_training_cost,
        "budget": render_budget,
        "budget_table": render_budget_table,
        "reduced_iso": lambda: render_sweep_report("sweep_reduced_iso", REDUCED_COMMANDS),
        "scratch_study": render_study,
    })  # fmt: skip
    for path in sorted((DATA / "transcribed").glob("*.json")):
        out.setdefault(path.stem, lambda n=path.stem: render_transcribed(n))
    return {name: _fitted(make, *SPLIT_KEYS.get(name, (3, None))) for name, make in out.items()}


#: Per table: its key columns and columns per part when split (default: 3 keys, equal parts).
SPLIT_KEYS = {"budget": (1, 4), "bench_planner": (2, None)}


def _fitted(make: Callable[[], str], keep: int, group: int | None) -> Callable[[], str]:
    return lambda: split_wide_tables(make(), keep, group)


HEADLINE = "paper_side_by_side"
START, END = "<!-- results:headline -->", "<!-- /results:headline -->"


def render() -> int:
    """Write every table; 1 if a table's result files are missing (named), else 0."""
    GENERATED.mkdir(exist_ok=True)
    missing = []
    for name, make in renderers().items():
        try:
            table = make()
        except FileNotFoundError as exc:
            missing.append(f"{name}: {exc.filename}")
            continue
        text = "<!-- made by docs/scripts/results.py from result files: do not edit -->\n\n"
        (GENERATED / f"{name}.md").write_text(text + table + "\n")
        print(f"docs/generated/{name}.md")
    readme = README.read_text()
    if START in readme and END in readme and not any(m.startswith(HEADLINE) for m in missing):
        head, rest = readme.split(START, 1)
        _, tail = rest.split(END, 1)
        README.write_text(f"{head}{START}\n{renderers()[HEADLINE]()}\n{END}{tail}")
        print("README.md (headline table)")
    for m in missing:
        print(
            f"results.py: no result files for {m} (python docs/scripts/results.py run ...)",
            file=sys.stderr,
        )
    return 1 if missing else 0


# ---------------------------------------------------------------------------- running
def _sh(command: str) -> None:
    argv = shlex.split(os.path.expandvars(command))
    if argv[0] == "relay-eval":
        argv = [sys.executable, "-m", "relay_gym.evaluation.cli", *argv[1:], "--no-progress"]
    elif argv[0] == "python":
        argv[0] = sys.executable
    print("$ " + command, file=sys.stderr, flush=True)
    subprocess.run(argv, cwd=REPO, check=True)


def run(name: str) -> None:
    os.environ.setdefault("RELAY_GYM_REFERENCE", str(REFERENCE))
    if name in EVAL_TABLES:
        t = EVAL_TABLES[name]
        folder = REPO / t.folder
        if folder.exists():
            shutil.rmtree(folder)
        for command in t.commands:
            _sh(command)
        collect(name)
    elif name == "models":
        for commands in MODELS_COMMANDS.values():
            for command in commands:
                _sh(command)
        collect("models")
    elif name == "planner":
        for commands in PLANNER_COMMANDS.values():
            for command in commands:
                _sh(command)
        collect("planner")
    elif name == "budget":
        out = subprocess.run(
            shlex.split(BUDGET_COMMAND.replace("python", sys.executable, 1)),
            cwd=REPO,
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        table = "\n".join(line for line in out.splitlines() if line.startswith("|"))
        (DATA / "budget").mkdir(parents=True, exist_ok=True)
        (DATA / "budget" / "comparison.md").write_text(table + "\n")
    else:
        raise SystemExit(f"results.py: no run for {name!r}; allowed: "
                         f"{', '.join([*EVAL_TABLES, 'models', 'planner', 'budget'])}")  # fmt: skip


def collect(name: str) -> None:
    """Copy the result files of ``name``'s run folder(s) into docs/data/."""
    if name == "models":
        for seed in MODELS_COMMANDS:
            dest = DATA / "models" / str(seed)
            dest.mkdir(parents=True, exist_ok=True)
            for m in read_models():
                src = REPO / "eval" / "out" / "models" / str(seed) / Path(m["file"]).stem
                if (src / "summary.csv").exists():
                    shutil.copy(src / "summary.csv", dest / (Path(m["file"]).stem + ".csv"))
        return
    if name == "planner":
        for seed in PLANNER_COMMANDS:
            dest = DATA / "planner" / str(seed)
            dest.mkdir(parents=True, exist_ok=True)
            for f in ("summary.csv", "run.json"):
                shutil.copy(REPO / "eval" / "out" / "planner" / str(seed) / f, dest / f)
            _repo_relative_paths(dest / "run.json")
        return
    t = EVAL_TABLES[name]
    dest = DATA / name
    dest.mkdir(parents=True, exist_ok=True)
    for f in ("summary.csv", "run.json", *t.extra):
        shutil.copy(REPO / t.folder / f, dest / f)
    _repo_relative_paths(dest / "run.json")
    if name == "reference500":
        _reference_means(dest)


def _reference_means(dest: Path) -> None:
    """The means of the paper's reported baseline on its 500 states, and how ours compare."""
    with open(REFERENCE / "baseline_reported_K3_iso_nojam_first500.csv", newline="") as fh:
        ref = {int(r["idx"]): r for r in csv.DictReader(fh)}
    with open(REPO / EVAL_TABLES["reference500"].folder / "results.csv", newline="") as fh:
        ours = {int(r["idx"]): r for r in csv.DictReader(fh) if r["policy"] == "baseline"}
    common = sorted(set(ref) & set(ours))
    higher = sum(float(ours[i]["V"]) > float(ref[i]["value"]) for i in common)
    shorter = sum(float(ours[i]["T_del"]) < float(ref[i]["delivery_time"]) for i in common)
    longer = sum(float(ours[i]["T_del"]) > float(ref[i]["delivery_time"]) for i in common)
    means = {
        "V": sum(float(ref[i]["value"]) for i in common) / len(common),
        "T_del": sum(float(ref[i]["delivery_time"]) for i in common) / len(common),
        "D_tot": sum(float(ref[i]["agent_sum_distance"]) for i in common) / len(common),
        "per_state": (f"state by state, our V is higher in {higher} of {len(common)} states; "
                      f"our T_del is shorter in {shorter} and longer in {longer}"),
    }  # fmt: skip
    (dest / "reference_means.json").write_text(json.dumps(means, indent=1) + "\n")


def main(argv: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("render", help="every table from the result files (= make docs-results)")
    sub.add_parser("list", help="the tables")
    names = [*EVAL_TABLES, "models", "planner"]
    sub.add_parser("run", help="play NAME's commands again, refresh docs/data/NAME").add_argument(
        "names", nargs="+", choices=[*names, "budget"]
    )
    sub.add_parser("collect", help="copy NAME's run folder's files into docs/data/").add_argument(
        "names", nargs="+", choices=names
    )
    args = parser.parse_args(argv)
    if args.command == "render":
        return render()
    if args.command == "list":
        for name in renderers():
            print(name)
    else:
        for name in args.names:
            (run if args.command == "run" else collect)(name)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
