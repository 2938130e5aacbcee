"""A ``relay-train`` run folder's model files: their names, and the one resolver of which file
plays the folder.

A run folder (:mod:`relay_gym.training.run`) is played by the first of

1. ``final_model.<suffix>`` (the run finished),
2. ``best_model.<suffix>`` (the best by held-out V so far: an interrupted or unfinished run),
3. the newest checkpoint ``checkpoints/step_<N>.<suffix>`` that loads (its metadata reads),

for the suffixes of the model formats (:data:`relay_gym.models.formats.SUFFIXES`), or by the one
model asked for (``final_model`` or ``best_model``: relay-eval ``--run-model``). When it is not
the final model, :func:`resolve_run_folder` says which file on stderr, once per folder and process
(``relay-eval: RUN: no final model (run interrupted at N game steps); playing best_model.zip``).
The trainers write these names (:data:`RUN_MODEL_STEMS`, :func:`checkpoint_name`). It is also
the one reader of a folder's ``status.json`` (:func:`read_status`) and of the TensorBoard unit
config.yaml records (:func:`slots_per_game_step`). This module imports no model format;
:mod:`relay_gym.models.formats` builds on it.
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

#: The models of a run folder, in the order a run folder is played by.
RUN_MODEL_STEMS = ("final_model", "best_model")
#: The folder of a run's checkpoints.
CHECKPOINTS = "checkpoints"
_STEP = re.compile(r"^step_(\d+)(\..+)$")  # the suffix (.zip, .pt, .set.pt) is checked below
_ANNOUNCED: set[str] = set()


def checkpoint_name(game_steps: int, suffix: str) -> str:
    """The file name of a run's checkpoint model at ``game_steps``: ``step_<12 digits><suffix>``."""
    return f"step_{int(game_steps):012d}{suffix}"


def read_status(folder: str | Path) -> dict[str, Any]:
    """A run folder's ``status.json`` mapping; empty when missing, unreadable or not a mapping."""
    try:
        data = json.loads((Path(folder) / "status.json").read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def slots_per_game_step(run: str | Path) -> int:
    """TensorBoard steps per game step of a run folder, from config.yaml: its
    ``tb_steps_per_game_step``, else (folders written before relay-train recorded it) K for SB3
    in the slot view, which counts one step per drone slot; 1 otherwise or without config.yaml."""
    cfg_path = Path(run) / "config.yaml"
    if not cfg_path.exists():
        return 1
    doc = yaml.safe_load(cfg_path.read_text()) or {}
    recorded = doc.get("tb_steps_per_game_step")
    if isinstance(recorded, int) and recorded >= 1:
        return recorded
    settings = doc.get("settings") or {}
    if settings.get("view") == "slot" and doc.get("framework") == "sb3":
        return int(settings.get("agents", 1))
    return 1


def resolve_run_folder(
    folder: str | Path,
    suffixes: tuple[str, ...],
    loads: Callable[[Path], bool],
    announce: bool = True,
    model: str | None = None,
) -> tuple[Path, str] | None:
    """(model file, which: ``final_model`` | ``best_model`` | ``checkpoint``) that plays the
    run folder (module docstring), among files with ``suffixes``; a checkpoint counts when
    ``loads(file)``. ``model`` (one of :data:`RUN_MODEL_STEMS`) asks for that model alone.
    None when there is none; ``announce`` prints the one line when the first found is not the
    final model."""
    if model is not None and model not in RUN_MODEL_STEMS:
        raise ValueError(f"run folder model: got {model!r}; allowed: {', '.join(RUN_MODEL_STEMS)}")
    p = Path(folder)
    if not p.is_dir():
        return None
    for stem in RUN_MODEL_STEMS if model is None else (model,):
        for suffix in suffixes:
            if (p / f"{stem}{suffix}").is_file():
                found = (p / f"{stem}{suffix}", stem)
                if announce and model is None and stem != "final_model":
                    _announce(p, found[0])
                return found
    if model is not None:
        return None
    steps = []
    if (p / CHECKPOINTS).is_dir():
        for f in (p / CHECKPOINTS).iterdir():
            m = _STEP.match(f.name)
            if m and m.group(2) in suffixes:
                steps.append((int(m.group(1)), f.name, f))
    for _, _, path in sorted(steps, reverse=True):
        if loads(path):
            if announce:
                _announce(p, path)
            return path, "checkpoint"
    return None


def _announce(folder: Path, model: Path) -> None:
    key = str(folder.resolve())
    if key in _ANNOUNCED:
        return
    _ANNOUNCED.add(key)
    status = read_status(folder)
    if "state" in status and "game_steps" in status:
        state = f"run {status['state']} at {status['game_steps']} game steps"
    else:
        state = "unfinished run"
    print(f"relay-eval: {folder}: no final model ({state}); playing "
          f"{model.relative_to(folder)}", file=sys.stderr)  # fmt: skip
