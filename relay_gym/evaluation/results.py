"""The per-state results file of a run folder and the run's description (``run.json``).

``results.csv`` has the header :data:`RESULTS_HEADER` and one line per played state::

    idx,K,scenario,policy,R,success,T_del,D_tot,V,budget,recipe

``idx`` is the state's index in its state set, ``success`` 1 or 0, ``T_del`` in steps (T_max when
not delivered), ``D_tot`` in R_com, floats in Python's ``repr`` (exact), ``recipe`` how the policy's
model was trained (:attr:`ResultsFile.recipes`; empty for a policy that is not a model). A file
written before the ``recipe`` column (header :data:`RESULT_COLUMNS`) is still read and resumed (its
lines are appended without it) and gains the column when a run completes
(:meth:`ResultsFile.write_sorted`). Lines are appended chunk by chunk and flushed, so a run that is
cut off keeps every finished chunk; a line cut in half by the interruption is dropped when the file
is opened again. A line is identified by its key (scenario, K, policy, idx); a rerun skips the keys
already in the file. When a run is done the file is rewritten sorted by key
(:meth:`ResultsFile.write_sorted`), so the same rows give the same bytes whatever order the chunks
finished in.

Opening a file checks every line (:func:`parse_row`: field count, integer and finite columns,
known scenario, 0/1 success), and a key written twice is repaired (identical lines: the copies are
removed and :attr:`ResultsFile.notes` says so) or refused (different figures for one key). A run
holds the folder's lock (:mod:`relay_gym.models.folder_lock`) from :func:`open_run_folder` to
:meth:`ResultsFile.close`, so a second writer is refused instead of duplicating rows.

``run.json`` describes the run folder: ``identity`` (what every result in the folder shares: the
state source, the horizon factor, the budget source, the policy seed, the chunk size and the game
parameters) and ``requests`` (each invocation's command line, scenarios, K, policies and state
count), and ``policies`` (what each policy label stands for: a registered name, an entry point,
or a model file's path and sha256). A run whose identity differs from the folder's, or that uses
a label for something else (a retrained model under the same file name), is refused, so results
of different configurations never mix.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from relay_gym.core.config import SCENARIOS
from relay_gym.core.engine import METRIC_NAMES, METRIC_TYPES
from relay_gym.models.atomic import write_text_atomically
from relay_gym.models.folder_lock import FolderLock

#: The per-state columns: the state's key and R, then the engine's episode metrics (the whole
#: header of a results.csv written before the ``recipe`` column).
RESULT_COLUMNS = ("idx", "K", "scenario", "policy", "R") + METRIC_NAMES
#: results.csv's header: the per-state columns, then the policy's recipe.
RESULTS_HEADER = RESULT_COLUMNS + ("recipe",)
RESULTS_NAME = "results.csv"
RUN_NAME = "run.json"

#: (scenario, K, policy, idx)
Key = tuple[str, int, str, int]


def check_labels(results: dict[str, np.ndarray], labels: list[str], what: str) -> None:
    """``ValueError`` naming the first of ``labels`` that no row of ``results`` (columns as
    :func:`read_results` returns them) has, and listing the labels present."""
    present = list(dict.fromkeys(results["policy"].tolist()))
    for label in labels:
        if label not in present:
            raise ValueError(f"{what}: the results hold no rows of policy {label!r}; labels "
                             f"present: {', '.join(present) or 'none'}")  # fmt: skip


def format_rows(
    scenario: str, K: int, policy: str, idx: np.ndarray, R: np.ndarray, metrics: dict
) -> list[tuple[Key, str]]:
    """(key, CSV line) per state of a played chunk; ``metrics`` as ``rollout`` returns them.
    The line holds :data:`RESULT_COLUMNS`; :meth:`ResultsFile.append` adds the recipe.

    Raises ``ValueError`` for a scenario or policy label that a CSV field cannot hold as is."""
    for name, label in (("scenario", scenario), ("policy", policy)):
        if any(c in label for c in ',"\n\r'):
            raise ValueError(f"results: {name} label {label!r} must not contain commas, quotes "
                             "or line breaks")  # fmt: skip
    lines = []
    columns = [np.asarray(metrics[name]).tolist() for name in METRIC_NAMES]
    for i, r, *values in zip(idx.tolist(), R.tolist(), *columns, strict=True):
        fields = [_format_metric(name, v) for name, v in zip(METRIC_NAMES, values, strict=True)]
        line = f"{i},{K},{scenario},{policy},{r!r}," + ",".join(fields)
        lines.append(((scenario, K, policy, i), line))
    return lines


def _format_metric(name: str, value: Any) -> str:
    """One metric as written in results.csv: integers for success (0/1) and T_del, else repr."""
    if METRIC_TYPES[name] in (bool, int):
        return str(int(value))
    return repr(float(value))


def _check_number(where: str, name: str, text: str, kind: type, low: float | None) -> float:
    """``text`` read as a number of ``kind`` (int or float), finite and >= ``low``."""
    try:
        value = int(text) if kind is int else float(text)
    except ValueError:
        value = None
    if value is None or not np.isfinite(value) or (low is not None and value < low):
        what = "an integer" if kind is int else "a finite number"
        bound = "" if low is None else f" >= {low:g}"
        raise ValueError(f"{where}: column {name!r} is {text!r}; expected {what}{bound}")
    return value


def parse_row(line: str, where: str, columns: tuple[str, ...] = RESULTS_HEADER) -> Key:
    """The key of one results line of a file with the header ``columns``, after checking every
    field; ``ValueError`` naming ``where`` and the column otherwise (R > 0, success 0 or 1, T_del
    and D_tot >= 0, V and budget finite; the recipe is free text)."""
    f = line.split(",")
    if len(f) != len(columns):
        raise ValueError(f"{where}: {len(f)} fields; expected {len(columns)}")
    row = dict(zip(columns, f, strict=True))
    if row["scenario"] not in SCENARIOS:
        raise ValueError(f"{where}: column 'scenario' is {row['scenario']!r}; allowed: "
                         f"{', '.join(SCENARIOS)}")  # fmt: skip
    if not row["policy"]:
        raise ValueError(f"{where}: column 'policy' is empty")
    idx = _check_number(where, "idx", row["idx"], int, 0)
    K = _check_number(where, "K", row["K"], int, 1)
    if row["success"] not in ("0", "1"):
        raise ValueError(f"{where}: column 'success' is {row['success']!r}; expected 0 or 1")
    _check_number(where, "R", row["R"], float, None)
    if not float(row["R"]) > 0:
        raise ValueError(f"{where}: column 'R' is {row['R']!r}; expected a number > 0")
    _check_number(where, "T_del", row["T_del"], int, 0)
    _check_number(where, "D_tot", row["D_tot"], float, 0)
    _check_number(where, "V", row["V"], float, None)
    _check_number(where, "budget", row["budget"], float, None)
    return (row["scenario"], int(K), row["policy"], int(idx))


class ResultsFile:
    """``DIR/results.csv``: opened for appending, with the keys already written in ``done``.

    ``notes`` lists the repairs made when the file was opened (for the user to see); ``lock``
    is the run folder's lock when :func:`open_run_folder` opened it (released by :meth:`close`).
    ``recipes`` (label -> how its model was trained) gives each appended line its recipe.
    """

    def __init__(self, path: str | os.PathLike, recipes: dict[str, str] | None = None) -> None:
        self.path = Path(path)
        #: label -> what it stands for, of every run in the folder (run.json's ``policies``)
        self.policies: dict[str, dict[str, Any]] = {}
        #: label -> its recipe ("" for a label it lacks)
        self.recipes: dict[str, str] = dict(recipes or {})
        #: the file's header: :data:`RESULTS_HEADER`, or :data:`RESULT_COLUMNS` for an older file
        self.columns: tuple[str, ...] = RESULTS_HEADER
        self.done: set[Key] = set()
        self.notes: list[str] = []
        self.lock: FolderLock | None = None
        if self.path.exists() and self.path.stat().st_size > 0:
            self._repair_and_scan()
        else:
            with open(self.path, "w") as fh:
                fh.write(",".join(RESULTS_HEADER) + "\n")

    def _repair_and_scan(self) -> None:
        text = self.path.read_text()
        if not text.endswith("\n"):  # the last line was cut off by an interruption
            text = text[: text.rfind("\n") + 1]
            self.path.write_text(text)
        lines = text.splitlines()
        if not lines or lines[0] not in (",".join(RESULTS_HEADER), ",".join(RESULT_COLUMNS)):
            raise ValueError(
                f"{self.path}: not a relay-eval results file (header "
                f"{lines[0] if lines else ''!r}; expected {','.join(RESULTS_HEADER)!r})"
            )
        self.columns = tuple(lines[0].split(","))
        kept: dict[Key, tuple[int, str]] = {}  # key -> (line number, line) of its first line
        removed = 0
        for line_no, line in enumerate(lines[1:], start=2):
            key = parse_row(line, f"{self.path}, line {line_no}", self.columns)
            if key in kept:
                first_no, first = kept[key]
                if first != line:
                    raise ValueError(
                        f"{self.path}: lines {first_no} and {line_no} hold different results for "
                        f"(scenario, K, policy, idx) = {key}; remove the wrong line or use "
                        "another --out"
                    )
                removed += 1
                continue
            kept[key] = (line_no, line)
        self.done = set(kept)
        if removed:
            self._replace([line for _, line in kept.values()])
            self.notes.append(
                f"{self.path}: removed {removed} duplicated lines (the same (scenario, K, policy, "
                "idx) with the same figures, written twice); each state is now counted once"
            )

    def _replace(self, lines: list[str]) -> None:
        """Replace the file by the header and ``lines``, atomically (a temporary file, fsynced)."""
        text = ",".join(self.columns) + "\n" + "".join(line + "\n" for line in lines)
        write_text_atomically(self.path, text, fsync=True)

    def write_sorted(self) -> None:
        """Rewrite the file with its lines sorted by key (scenario, K, policy, idx); an older
        file's lines gain their recipe (:attr:`recipes`)."""
        lines = self.path.read_text().splitlines()[1:]
        keyed = [(parse_row(line, str(self.path), self.columns), line) for line in lines]
        if self.columns != RESULTS_HEADER:
            keyed = [(key, line + self._recipe_field(key[2], RESULTS_HEADER))
                     for key, line in keyed]  # fmt: skip
            self.columns = RESULTS_HEADER
        self._replace([line for _, line in sorted(keyed)])

    def _recipe_field(self, label: str, columns: tuple[str, ...]) -> str:
        """``,RECIPE`` of ``label`` for a line of a file with ``columns`` ("" without the
        column); ``ValueError`` for a recipe a CSV field cannot hold as is."""
        if "recipe" not in columns:
            return ""
        text = self.recipes.get(label, "")
        if any(c in text for c in ',"\n\r'):
            raise ValueError(f"results: recipe {text!r} of {label!r} must not contain commas, "
                             "quotes or line breaks")  # fmt: skip
        return "," + text

    def close(self) -> None:
        """Release the run folder's lock (if this file holds it)."""
        if self.lock is not None:
            self.lock.release()
            self.lock = None

    def append(self, rows: list[tuple[Key, str]]) -> int:
        """Append the rows whose key is not written yet; flush to disk; return how many."""
        new = [(key, line + self._recipe_field(key[2], self.columns))
               for key, line in rows if key not in self.done]  # fmt: skip
        if new:
            with open(self.path, "a") as fh:
                fh.write("".join(line + "\n" for _, line in new))
                fh.flush()
                os.fsync(fh.fileno())
            self.done.update(key for key, _ in new)
        return len(new)


def read_results(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Every line of a results file as column arrays (numbers as numbers); ``recipe`` is ""
    on every line of a file written before the column."""
    head, *lines = Path(path).read_text().splitlines() or [""]
    columns = RESULT_COLUMNS if head == ",".join(RESULT_COLUMNS) else RESULTS_HEADER
    fields = [line.split(",") for line in lines if line.count(",") == len(columns) - 1]
    cols = list(zip(*fields, strict=True)) if fields else [()] * len(columns)
    raw = dict(zip(columns, cols, strict=True))
    return {
        "idx": np.array(raw["idx"], dtype=np.int64),
        "K": np.array(raw["K"], dtype=np.int64),
        "scenario": np.array(raw["scenario"], dtype=str),
        "policy": np.array(raw["policy"], dtype=str),
        "R": np.array(raw["R"], dtype=np.float64),
        **{name: _metric_column(name, raw[name]) for name in METRIC_NAMES},
        "recipe": np.array(raw.get("recipe", [""] * len(fields)), dtype=str),
    }


def played_agents(table: dict[str, np.ndarray], scenario: str, policy: str) -> list[int]:
    """The K, ascending, at which ``policy`` played ``scenario`` in ``table``
    (:func:`read_results`)."""
    mine = (table["scenario"] == scenario) & (table["policy"] == policy)
    return sorted({int(k) for k in table["K"][mine]})


def policy_rows(
    table: dict[str, np.ndarray], scenario: str, K: int, policy: str
) -> dict[int, tuple[float, float, int]]:
    """``{idx: (R, V, success)}`` of the lines of ``policy`` at (``scenario``, ``K``) in
    ``table`` (:func:`read_results`; R in R_com, V in the game's value units, success 1 or 0)."""
    sel = (table["scenario"] == scenario) & (table["K"] == K) & (table["policy"] == policy)
    return {
        int(i): (float(r), float(v), int(s))
        for i, r, v, s in zip(
            table["idx"][sel], table["R"][sel], table["V"][sel], table["success"][sel], strict=True
        )
    }


def _metric_column(name: str, values: tuple[str, ...]) -> np.ndarray:
    """A metric's column of results.csv as the array type the engine reports it in."""
    kind = METRIC_TYPES[name]
    if kind is bool:
        return np.array(values, dtype=np.int64).astype(bool)
    return np.array(values, dtype=np.int64 if kind is int else np.float64)


def open_run_folder(
    out: str | os.PathLike,
    identity: dict[str, Any],
    request: dict[str, Any],
    policies: dict[str, dict[str, Any]] | None = None,
) -> ResultsFile:
    """Create or reopen the run folder ``out`` for a run of ``identity``; record ``request``.

    ``policies`` (label -> what the label stands for, e.g. a model file's path and sha256) is
    merged into the folder's ``policies``: new labels are added, and a label already in the
    folder must stand for the same thing.

    Raises ``ValueError`` when another process holds the folder's lock (it is taken first, and
    kept by the returned file until its ``close()``), when the folder holds results of another
    identity, a label of ``policies`` the folder knows as something else, results without a
    ``run.json``, or a results file with bad or conflicting lines.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lock = FolderLock(out).acquire()
    try:
        results = _open_locked(out, identity, request, policies)
    except BaseException:
        lock.release()
        raise
    results.lock = lock
    return results


def same_policy(old: dict[str, Any], new: dict[str, Any], folder: Path) -> bool:
    """Whether two records of a policy label stand for the same policy: equal, or the same model
    file (its kind, sha256 and metadata sha256) at the same path relative to the run folder
    ``folder``, so a results tree moved or copied elsewhere (another path, another machine)
    keeps its evaluations: the model's path relative to the folder (``../final_model.zip``)
    must end the recorded absolute path."""
    if old == new:
        return True
    if "sha256" not in old or not isinstance(old.get("path"), str) or "path" not in new:
        return False
    if any(old.get(k) != new.get(k) for k in (set(old) | set(new)) - {"path"}):
        return False
    rel = Path(os.path.relpath(new["path"], folder.resolve())).parts
    below = tuple(p for p in rel if p != os.pardir)
    return Path(old["path"]).parts[-len(below) :] == below


def _open_locked(
    out: Path,
    identity: dict[str, Any],
    request: dict[str, Any],
    policies: dict[str, dict[str, Any]] | None,
) -> ResultsFile:
    run_path, results_path = out / RUN_NAME, out / RESULTS_NAME
    identity = json.loads(json.dumps(identity))  # normalised (tuples -> lists) for comparison
    if run_path.exists():
        run = json.loads(run_path.read_text())
        old = run.get("identity")
        if old != identity:
            diff = sorted(
                k for k in set(old or {}) | set(identity) if (old or {}).get(k) != identity.get(k)
            )
            details = "; ".join(
                f"{k}: folder has {(old or {}).get(k)!r}, this run {identity.get(k)!r}"
                for k in diff
            )
            raise ValueError(
                f"{out}: holds results of another configuration ({details}); use another --out "
                "or remove the folder"
            )
    elif results_path.exists():
        raise ValueError(f"{out}: has a {RESULTS_NAME} but no {RUN_NAME}; use another --out")
    else:
        run = {"identity": identity, "requests": []}
    if policies:
        known = run.setdefault("policies", {})
        for label, spec in json.loads(json.dumps(policies)).items():
            if label in known and not same_policy(known[label], spec, out):
                raise ValueError(
                    f"{out}: policy {label!r} stood for {known[label]!r} in the runs in this "
                    f"folder, this run it is {spec!r} (a changed model file?); use another --out "
                    "or remove the folder"
                )
            known[label] = spec
    results = ResultsFile(results_path)  # checked (and repaired) before the request is recorded
    results.policies = run.get("policies", {})
    run["requests"].append(request)
    write_text_atomically(run_path, json.dumps(run, indent=2) + "\n")
    return results
