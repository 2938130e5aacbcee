"""The set-model file format by name alone, without torch: what a model-format registry needs
to recognise and describe a team-size-invariant set model; loading it is
:func:`relay_gym.evaluation.set_models.load_set_policy` (which imports torch, and this module:
so the registry imports that one lazily, as it does for the other formats).

Its entry in :data:`relay_gym.evaluation.model_formats.FORMATS` comes **before** the
torch-actor entry (whose suffix ``.pt`` also ends ``.set.pt``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

META_FORMAT = "relay-gym-set"
META_VERSION = 1
#: Suffix of a set model file: ``.set.pt``.
SUFFIX = ".set.pt"
#: The model file a set-trainer run folder is played by.
RUN_MODEL = "final_model.set.pt"


def meta_path(path: str | os.PathLike) -> Path:
    """``dir/name.set.pt`` -> ``dir/name.set.meta.json`` (the ``.pt`` replaced, as for every
    model file of the harness)."""
    p = Path(path)
    stem = p.name[:-3] if p.name.endswith(".pt") else p.name
    return p.with_name(stem + ".meta.json")


def is_set_model_path(name: str | os.PathLike) -> bool:
    """Whether ``name`` denotes a set model, by its name: a ``.set.pt`` file, or a folder
    holding ``final_model.set.pt``."""
    p = Path(name)
    return p.name.endswith(SUFFIX) or (p.is_dir() and (p / RUN_MODEL).is_file())


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The checked metadata beside the set model at ``path`` (``ValueError``)."""
    from relay_gym.core.config import SCENARIOS
    from relay_gym.evaluation.metadata import read_meta_file

    required = ("scenario", "observation", "action_type", "n_agents_seen", "arch")
    hint = "save set models with relay_gym.evaluation.set_models.save_set_model"
    mp = meta_path(path)
    meta = read_meta_file(mp, META_FORMAT, META_VERSION, required, f"set model {str(path)!r}", hint)
    if meta["scenario"] not in SCENARIOS:
        raise ValueError(f"{str(mp)!r}: unknown scenario {meta['scenario']!r}")
    return meta


def describe(meta: dict[str, Any]) -> str:
    """One line about a set model from its metadata."""
    frames = sum(int(v) for v in (meta.get("frames_per_k") or {}).values())
    seen = ",".join(str(k) for k in meta.get("n_agents_seen", []))
    return (
        f"{meta.get('algorithm')} (set observation, {meta.get('action_type')} actions, "
        "team-size invariant), "
        f"{meta.get('scenario')}, trained on K={seen}, {frames} game steps"
    )
