"""Ship the final models of finished relay-train runs into models/ and list them in models.csv.

    .venv/bin/python train/ship_models.py runs/ppo_bc_iso_K3 runs/mappo_iso_K3[:NAME[:best]] ...

For each run folder: its final model (``final_model.zip`` for SB3, ``final_model.pt`` for
TorchRL/BenchMARL, ``final_model.set.pt`` for a set actor; with ``:best``, its ``best_model``
by the run's own held-out evaluations) and the metadata beside it are copied to
``models/<NAME>.<ext>`` (NAME: the run folder's name unless given after a colon), and
``models/models.csv`` gets (or replaces) the run's row: ``file`` (what ``relay-eval --policy
models/<file>`` plays), ``algorithm``, ``framework``, ``scenario``, ``K``, ``observation``,
``action_type``, ``train_steps`` (game steps = frames), ``train_minutes`` (wall clock of the run
as the queue log of ``train/run_queue.sh`` recorded it, else the SB3 trainer's ``wall_s``),
``seed``, ``recipe`` (``from scratch`` or ``warm start from EXPERT``: the command's
``--warm-start``, checked against the metadata's ``warm_start`` where it has one) and ``command``
(the relay-train command of ``config.yaml``; a best model adds ``# best_model at N game steps``).
``train_steps`` and ``train_minutes`` are the whole run's: choosing the best took all of it.
A set model's ``K`` is the K it was trained on; ``eval_K`` (the K of its evaluation) is
filled by hand. Unfinished runs are refused; the table is
written whole and then moved into place.
"""

from __future__ import annotations

import csv
import json
import os
import shlex
import shutil
import sys
from datetime import datetime
from pathlib import Path

import yaml

from relay_gym.models.envelope import FROM_SCRATCH, UNKNOWN_RECIPE, recipe, recipe_label
from relay_gym.models.formats import SUFFIXES, meta_path

REPO = Path(__file__).resolve().parents[1]
MODELS = REPO / "models"
COLUMNS = ("file", "algorithm", "framework", "scenario", "K", "observation", "action_type",
           "train_steps", "train_minutes", "seed", "recipe", "command", "eval_K")  # fmt: skip


def queue_minutes(run: Path) -> str:
    """Minutes between the queue log's last ``start`` and ``exit 0`` lines of ``run``."""
    start = end = None
    for log in sorted((REPO / "runs").glob("queue_*.log")):
        for line in log.read_text().splitlines():
            stamp, _, rest = line.partition(" ")
            if rest.startswith("start:") and f"--out runs/{run.name} " in rest + " ":
                start, end = stamp, None
            elif rest.startswith("exit 0:") and rest.split()[-1] == f"runs/{run.name}":
                end = stamp
    if start is None or end is None:
        return ""
    fmt = "%Y-%m-%dT%H:%M:%SZ"
    minutes = (datetime.strptime(end, fmt) - datetime.strptime(start, fmt)).total_seconds() / 60
    return f"{minutes:.1f}"


def _status_minutes(status: dict) -> str:
    """relay-train's wall clock of the run (status.json's ``elapsed_s``), in minutes."""
    elapsed = status.get("elapsed_s")
    return f"{elapsed / 60:.1f}" if isinstance(elapsed, (int, float)) and elapsed > 0 else ""


def repo_relative(argv: list[str]) -> list[str]:
    """``argv`` with every argument that is a path inside the repository made relative to it
    (a sweep's ``--out`` is absolute; models.csv's commands are run from the repository)."""
    out = []
    for arg in argv:
        path = Path(arg)
        if path.is_absolute() and path.resolve().is_relative_to(REPO):
            arg = str(path.resolve().relative_to(REPO))
        out.append(arg)
    return out


def _metadata_minutes(meta: dict) -> str:
    """The training wall clock the SB3 trainer records in the metadata (``extra.wall_s``)."""
    wall = (meta.get("extra") or {}).get("wall_s")
    return f"{wall / 60:.1f}" if wall else ""


def command_recipe(command: str) -> str:
    """How the relay-train ``command`` trains: ``warm start from EXPERT`` where it has
    ``--warm-start EXPERT`` (or ``--warm-start=EXPERT``), else ``from scratch``."""
    argv = shlex.split(command, comments=True)
    for i, arg in enumerate(argv):
        if arg.startswith("--warm-start="):
            return recipe_label(arg.partition("=")[2])
        if arg == "--warm-start":
            if i + 1 == len(argv):
                raise ValueError(f"command {command!r}: --warm-start without an expert")
            return recipe_label(argv[i + 1])
    return FROM_SCRATCH


def row_recipe(command: str, meta: dict) -> str:
    """The models.csv ``recipe`` of a model: its command's (:func:`command_recipe`);
    ``ValueError`` where the metadata records another."""
    text = command_recipe(command)
    recorded = recipe(meta)
    if recorded not in (UNKNOWN_RECIPE, text):
        raise ValueError(f"the command says {text!r}, the model's metadata {recorded!r}")
    return text


def trained_agents(meta: dict) -> str:
    """models.csv's ``K``: the metadata's ``n_agents``; for a set model the K it was trained on
    (``1-9`` for a contiguous range, else the K separated by spaces)."""
    if "n_agents" in meta:
        return str(meta["n_agents"])
    seen = sorted(int(k) for k in meta["n_agents_seen"])
    if seen == list(range(seen[0], seen[-1] + 1)) and len(seen) > 2:
        return f"{seen[0]}-{seen[-1]}"
    return " ".join(map(str, seen))


def ship(run: Path, name: str, which: str = "final") -> dict[str, str]:
    """Copy the run's final (or best) model into models/ as ``name`` and return its models.csv
    row."""
    status = json.loads((run / "status.json").read_text())
    if status.get("state") != "finished":
        raise SystemExit(f"ship_models: {run} is not finished ({status.get('state')!r})")
    if which not in ("final", "best"):
        raise SystemExit(f"ship_models: {run}: got {which!r} after the name; allowed: best")
    config = yaml.safe_load((run / "config.yaml").read_text())
    suffix = next((ext for ext in SUFFIXES if (run / f"{which}_model{ext}").exists()), None)
    if suffix is None:
        raise SystemExit(f"ship_models: {run} has no {which} model")
    model = run / f"{which}_model{suffix}"
    meta_file = meta_path(model)
    meta = json.loads(meta_file.read_text())
    target = MODELS / f"{name}{suffix}"
    shutil.copyfile(model, target)
    shutil.copyfile(meta_file, meta_path(target))
    settings = config["settings"]
    command = shlex.join(repo_relative(config["command"]))
    if which == "best":
        command += f"  # best_model at {(meta.get('extra') or {})['game_steps']} game steps"
    try:
        how = row_recipe(command, meta)
    except ValueError as exc:
        raise SystemExit(f"ship_models: {run}: {exc}") from None
    return {
        "file": target.name,
        "algorithm": settings["algo"],
        "framework": meta.get("framework", "sb3"),
        "scenario": meta["scenario"],
        "K": trained_agents(meta),
        "observation": meta["observation"],
        "action_type": meta["action_type"],
        "train_steps": str(status["game_steps"]),
        "train_minutes": queue_minutes(run) or _status_minutes(status) or _metadata_minutes(meta),
        "seed": str(settings["seed"]),
        "recipe": how,
        "command": command,
    }


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__)
        return 2
    table = MODELS / "models.csv"
    rows: dict[str, dict[str, str]] = {}
    if table.exists():
        with open(table, newline="") as fh:
            rows = {r["file"]: r for r in csv.DictReader(fh)}
    for arg in argv:
        folder, _, rest = arg.partition(":")
        name, _, which = rest.partition(":")
        row = ship(Path(folder), name or Path(folder).name, which or "final")
        rows[row["file"]] = row
        print(f"ship_models: {folder} -> models/{row['file']}")
    tmp = table.with_name(table.name + ".partial")
    with open(tmp, "w", newline="") as fh:  # written whole, then moved over the table
        writer = csv.DictWriter(fh, fieldnames=COLUMNS, lineterminator="\n", restval="")
        writer.writeheader()
        for key in sorted(rows):
            writer.writerow(rows[key])
    os.replace(tmp, table)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
