"""The one metadata envelope of every model format: the ``.meta.json`` beside a model file,
written (:func:`envelope`, :func:`save_with_metadata`) and read (:func:`read_meta_file`) in one
place.

Every format's metadata has the fields ``format``, ``version``, ``algorithm``, ``scenario``,
``horizon_factor``, ``game`` (the RelayConfig fields of the training game), the versions of the
libraries that wrote it, ``extra`` (the trainer's own, e.g. game steps and seed) and, in models
saved since the warm start became an explicit choice, ``warm_start``: ``null`` (trained from
scratch) or a dict naming the ``expert`` it imitated first (``planner`` or ``baseline``). Each
format adds its own fields (:mod:`relay_gym.models.formats`). :func:`recipe` reads the warm start
back in the words of :func:`recipe_label`, the one spelling of a recipe wherever a result travels.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from relay_gym.core.config import RelayConfig, config_field_names
from relay_gym.models.atomic import write_atomically, write_text_atomically

#: ``warm_start=`` default of the savers: the trainer did not say (the field is left out).
NOT_RECORDED: Any = type("NotRecorded", (), {"__repr__": lambda self: "NOT_RECORDED"})()
#: relay-eval's recipe of a model trained from scratch, and of one whose metadata does not say.
FROM_SCRATCH = "from scratch"
UNKNOWN_RECIPE = "unknown"


def recipe_label(warm_start: Any) -> str:
    """How a model is (or was) trained, in the words every writer uses (the model metadata's
    :func:`recipe`, models.csv, config.yaml's ``recipe.label``, relay-eval's ``recipe`` columns,
    relay-sweep's labels and report): ``from scratch`` for None or False, else ``warm start from
    EXPERT``. ``warm_start`` is an expert's name, a mapping with ``expert`` (as config.yaml
    records the setting), an object with ``.expert`` (a ``WarmStartSettings``) or True; an expert
    left out is ``baseline``, the setting's default."""
    if warm_start is None or warm_start is False:
        return FROM_SCRATCH
    if isinstance(warm_start, str):
        expert = warm_start
    elif isinstance(warm_start, Mapping):
        expert = warm_start.get("expert") or "baseline"
    else:
        expert = getattr(warm_start, "expert", None) or "baseline"
    return f"warm start from {expert}"


def envelope(
    fmt: str,
    version: int,
    config: RelayConfig,
    *,
    algorithm: str,
    fields: dict[str, Any],
    versions: dict[str, str],
    extra: dict[str, Any] | None = None,
    warm_start: Any = NOT_RECORDED,
) -> dict[str, Any]:
    """The metadata of a model of format ``fmt``: the common fields (module docstring), the
    format's ``fields`` and the library ``versions`` (e.g. ``{"torch_version": "2.13.0"}``).
    ``warm_start`` None or ``{"expert": NAME, ...}`` is recorded; :data:`NOT_RECORDED` leaves it
    out."""
    meta: dict[str, Any] = {"format": fmt, "version": version, "algorithm": algorithm, **fields}
    meta["scenario"] = config.scenario
    meta["horizon_factor"] = float(config.horizon_factor)
    meta["game"] = dataclasses.asdict(config)
    meta.update(versions)
    meta["extra"] = dict(extra or {})
    if warm_start is not NOT_RECORDED:
        if warm_start is not None and not (
            isinstance(warm_start, dict) and isinstance(warm_start.get("expert"), str)
        ):
            raise ValueError(f"warm_start: got {warm_start!r}; allowed: None or a dict with "
                             "'expert' (planner or baseline)")  # fmt: skip
        meta["warm_start"] = warm_start
    return meta


def save_with_metadata(
    path: Path, meta_path: Path, write_model: Callable[[Path], object], meta: dict[str, Any]
) -> Path:
    """Write the model (``write_model(tmp)``) and then its metadata, each atomically
    (:mod:`relay_gym.models.atomic`); returns ``path``."""
    write_atomically(path, write_model)
    write_text_atomically(meta_path, json.dumps(meta, indent=2) + "\n")
    return path


def read_meta_file(
    path: Path, fmt: str, version: int, required: tuple[str, ...], what: str, hint: str
) -> dict[str, Any]:
    """The JSON metadata at ``path``, checked to be format ``fmt`` version ``version`` with the
    ``required`` fields. ``ValueError`` names the file; a missing file names ``what`` (the model)
    and ``hint`` (how such models are saved)."""
    if not path.exists():
        raise ValueError(f"{what}: no metadata file {str(path)!r}; {hint}")
    try:
        meta = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{str(path)!r}: not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{str(path)!r}: not a JSON object")
    if meta.get("format") != fmt or meta.get("version") != version:
        raise ValueError(
            f"{str(path)!r}: format {meta.get('format')!r} version {meta.get('version')!r}; "
            f"expected {fmt!r} version {version}"
        )
    missing = [k for k in required if k not in meta]
    if missing:
        raise ValueError(f"{str(path)!r}: missing fields {missing}")
    return meta


def recipe(meta: dict[str, Any]) -> str:
    """How the model was trained, from its metadata's ``warm_start`` (top level, or under
    ``extra`` where relay-train writes it): ``from scratch`` (null),
    ``warm start from EXPERT`` (a dict naming it), ``unknown`` (no such field: a model saved
    before the field existed; nothing is guessed from its name)."""
    extra = meta.get("extra") or {}
    if "warm_start" in meta:
        ws = meta["warm_start"]
    elif "warm_start" in extra:  # relay-train writes it beside the other run facts
        ws = extra["warm_start"]
    else:
        return UNKNOWN_RECIPE
    if ws is None:
        return FROM_SCRATCH
    if isinstance(ws, dict) and isinstance(ws.get("expert"), str) and ws["expert"]:
        return recipe_label(ws["expert"])
    return UNKNOWN_RECIPE


def describe(meta: dict[str, Any]) -> str:
    """One line about a (fixed-K) model from its metadata."""
    steps = (meta.get("extra") or {}).get("game_steps", (meta.get("extra") or {}).get("frames"))
    at = f", {steps} game steps" if steps is not None else ""
    k = f"K={meta.get('n_agents')}"
    if meta.get("team_size_invariant"):
        k = f"team-size invariant, trained at {k}"
    return (f"{meta.get('algorithm')} ({meta.get('view', 'agent')} view, "
            f"{meta.get('observation')} observation, {meta.get('action_type')} actions), "
            f"{k} {meta.get('scenario')}, recipe: {recipe(meta)}{at}")  # fmt: skip


def trained_config(meta: dict[str, Any]) -> RelayConfig:
    """The RelayConfig the model was trained on, from its metadata."""
    game = {k: v for k, v in meta.get("game", {}).items() if k in config_field_names()}
    if not game:
        k = meta.get("n_agents") or max(meta.get("n_agents_seen") or [3])
        return RelayConfig.for_scenario(
            meta["scenario"], k, horizon_factor=meta.get("horizon_factor", 1.5)
        )
    return RelayConfig(**game)
