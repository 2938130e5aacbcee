"""The one registry of saved-model formats, shared by the harness and the trainers.

Each :class:`ModelFormat` says how to **recognise** a model file of its format, where its
**metadata** is and how to read it, how to **load** it as a
:class:`~relay_gym.core.policy.BatchPolicy`, and how to **describe** it in one line:

* ``"sb3 model"``: a Stable-Baselines3 ``.zip`` with ``.meta.json``
  (:mod:`relay_gym.evaluation.sb3_models`; rl-zoo3 run folders play through it too);
* ``"torch model"``: a TorchRL / BenchMARL actor ``.pt`` with ``.meta.json``
  (:mod:`relay_gym.evaluation.torch_models`).

A new format is one entry of :data:`FORMATS`; :func:`find_model` and :func:`load_model`, which
the harness's ``--policy`` resolution uses
(:func:`relay_gym.evaluation.entry_points.resolve_policy`), need no other change.

Run folders
-----------
A ``relay-train`` run folder is played by its final model, else its best model, else its
newest checkpoint, and says which on stderr (:mod:`relay_gym.evaluation.run_models`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from relay_gym.evaluation import run_models, set_format


def _sb3_meta(path: Path) -> Path:
    from relay_gym.evaluation.sb3_models import meta_path

    return meta_path(path)


def _sb3_read(path: Path) -> dict[str, Any]:
    from relay_gym.evaluation.sb3_models import read_metadata

    return read_metadata(path)


def _sb3_load(path: Path, config: Any, deterministic: bool, seed: int | None) -> Any:
    from relay_gym.evaluation.sb3_models import load_sb3_policy

    return load_sb3_policy(path, config, deterministic=deterministic, seed=seed)


def _torch_meta(path: Path) -> Path:
    from relay_gym.evaluation.torch_models import meta_path

    return meta_path(path)


def _torch_read(path: Path) -> dict[str, Any]:
    from relay_gym.evaluation.torch_models import read_metadata

    return read_metadata(path)


def _torch_load(path: Path, config: Any, deterministic: bool, seed: int | None) -> Any:
    from relay_gym.evaluation.torch_models import load_torch_policy

    return load_torch_policy(path, config, deterministic=deterministic, seed=seed)


def _set_load(path: Path, config: Any, deterministic: bool, seed: int | None) -> Any:
    from relay_gym.evaluation.set_models import load_set_policy

    return load_set_policy(path, config, deterministic=deterministic, seed=seed)


def _describe(meta: dict[str, Any]) -> str:
    steps = (meta.get("extra") or {}).get("game_steps", (meta.get("extra") or {}).get("frames"))
    at = f", {steps} game steps" if steps is not None else ""
    k = f"K={meta.get('n_agents')}"
    if meta.get("team_size_invariant"):
        k = f"team-size invariant, trained at {k}"
    return (f"{meta.get('algorithm')} ({meta.get('view', 'agent')} view, "
            f"{meta.get('observation')} observation, {meta.get('action_type')} actions), "
            f"{k} {meta.get('scenario')}{at}")  # fmt: skip


@dataclass(frozen=True)
class ModelFormat:
    """One saved-model format (module docstring)."""

    name: str
    """The harness's policy kind (``relay_gym.evaluation.entry_points.POLICY_KINDS``)."""
    suffix: str
    """The model file's suffix."""
    meta_path: Callable[[Path], Path]
    """Where the metadata of a model file is."""
    read_metadata: Callable[[Path], dict[str, Any]]
    """The checked metadata of a model file (``ValueError``)."""
    load: Callable[[Path, Any, bool, int | None], Any]
    """``load(path, config, deterministic, seed)``: the model as a BatchPolicy."""
    describe: Callable[[dict[str, Any]], str] = _describe
    """One line about a model from its metadata."""

    def recognise(self, path: str | Path) -> bool:
        """Whether ``path`` names a model file of this format (by its name)."""
        return str(path).endswith(self.suffix)

    def has_metadata(self, path: Path) -> bool:
        return self.meta_path(path).is_file()


FORMATS: tuple[ModelFormat, ...] = (
    # before "torch model": a set model's .set.pt also ends in .pt
    ModelFormat(
        "set model",
        set_format.SUFFIX,
        set_format.meta_path,
        set_format.read_metadata,
        _set_load,
        set_format.describe,
    ),
    ModelFormat("torch model", ".pt", _torch_meta, _torch_read, _torch_load),
    ModelFormat("sb3 model", ".zip", _sb3_meta, _sb3_read, _sb3_load),
)


def format_named(name: str) -> ModelFormat:
    """The format of a policy kind name (``ValueError`` if none)."""
    for fmt in FORMATS:
        if fmt.name == name:
            return fmt
    raise ValueError(f"model format: got {name!r}; allowed: {', '.join(f.name for f in FORMATS)}")


def format_of_file(path: str | Path) -> ModelFormat | None:
    """The format whose suffix ``path`` has, or None."""
    for fmt in FORMATS:
        if fmt.recognise(path):
            return fmt
    return None


@dataclass(frozen=True)
class FoundModel:
    """A model file to play, its format and, for a run folder, which of its models it is."""

    path: Path
    format: ModelFormat
    which: str = "file"
    """``file`` (named directly), ``final_model``, ``best_model`` or ``checkpoint``."""


def run_folder_model(path: str | Path, announce: bool = True) -> FoundModel | None:
    """The model a relay-train run folder is played by
    (:func:`relay_gym.evaluation.run_models.run_folder_model`), or None."""
    found = run_models.run_folder_model(path, tuple(f.suffix for f in FORMATS), announce)
    if found is None:
        return None
    fmt = format_of_file(found[0])
    assert fmt is not None
    return FoundModel(found[0], fmt, found[1])


def find_model(name: str | Path) -> FoundModel | None:
    """The model a ``--policy`` name denotes: a file with a format's suffix (it need not
    exist yet: loading says so), a relay-train run folder (:func:`run_folder_model`), or an
    rl-zoo3 run folder (SB3); None for anything else."""
    from relay_gym.evaluation.zoo_models import is_zoo_run_folder, zoo_model_file

    text = str(name)
    fmt = format_of_file(text)
    if fmt is not None:
        return FoundModel(Path(text), fmt)
    p = Path(text)
    if not p.is_dir():
        return None
    if is_zoo_run_folder(p):
        return FoundModel(zoo_model_file(p), format_named("sb3 model"), "rl-zoo3")
    return run_folder_model(p)


def load_model(
    name: str | Path, config: Any = None, deterministic: bool = True, seed: int | None = 0
) -> Any:
    """The model ``name`` denotes (:func:`find_model`) as a BatchPolicy; ``ValueError``."""
    found = find_model(name)
    if found is None:
        raise ValueError(f"--policy: {str(name)!r} is not a model file or a run folder")
    return found.format.load(found.path, config, deterministic, seed)


def describe_model(name: str | Path) -> str:
    """One line about the model ``name`` denotes, from its metadata (``ValueError``)."""
    found = find_model(name)
    if found is None:
        raise ValueError(f"{str(name)!r} is not a model file or a run folder with a model")
    return f"{found.path}: {found.format.describe(found.format.read_metadata(found.path))}"
