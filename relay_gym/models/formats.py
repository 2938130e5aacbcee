"""The one registry of saved-model formats; every list of suffixes and kinds is derived from it.

Each :class:`ModelFormat` is a name (the harness's policy kind), the model file's suffix and the
module that reads, loads and describes such files:

* ``"set model"``: a team-size-invariant set actor ``.set.pt`` (:mod:`relay_gym.models.set_model`);
* ``"torch model"``: a TorchRL / BenchMARL actor ``.pt`` (:mod:`relay_gym.models.torch_actor`);
* ``"sb3 model"``: a Stable-Baselines3 ``.zip`` (:mod:`relay_gym.models.sb3`; rl-zoo3 run
  folders play through it too: :mod:`relay_gym.models.zoo`).

Every model file has its metadata beside it (:func:`meta_path`: the file's last suffix replaced
by ``.meta.json``; :mod:`relay_gym.models.envelope`). A format's module provides
``read_metadata(path)``, ``load_policy(path, config, deterministic, seed)`` and ``describe(meta)``;
the registry imports it only when it is used (torch and SB3 load only for their own formats). A
new format is one module and one record of :data:`FORMATS`.

A ``--policy`` name denotes a model (:func:`find_model`) when it ends in a format's suffix, or is
a relay-train run folder (played by its final model, else its best model, else the newest
checkpoint whose metadata reads: :func:`relay_gym.models.run_folder.resolve_run_folder`), or an
rl-zoo3 run folder.
"""

from __future__ import annotations

import hashlib
import importlib
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

from relay_gym.models import run_folder


@dataclass(frozen=True)
class ModelFormat:
    """One saved-model format (module docstring)."""

    name: str
    """The harness's policy kind (:data:`MODEL_KINDS`)."""
    suffix: str
    """The model file's suffix."""
    module: str
    """The module that reads, loads and describes its files."""

    @property
    def code(self) -> ModuleType:
        return importlib.import_module(self.module)

    def recognise(self, path: str | Path) -> bool:
        """Whether ``path`` names a model file of this format (by its name)."""
        return str(path).endswith(self.suffix)

    def meta_path(self, path: str | Path) -> Path:
        """Where the metadata of a model file of this format is."""
        return meta_path(self.model_file(path))

    def model_file(self, path: str | Path) -> Path:
        """The model file ``path`` names: itself, with the suffix added when it is missing, or
        a relay-train run folder's model of this format (:func:`run_folder_model`)."""
        p = Path(path)
        if p.is_dir():
            found = run_folder_model(p)
            if found is not None and found.format == self:
                return found.path
            stems = " or ".join(f"{s}{self.suffix}" for s in run_folder.RUN_MODEL_STEMS)
            raise ValueError(f"run folder {str(p)!r}: no {stems} or checkpoint "
                             f"{self.name} with metadata")  # fmt: skip
        return p if self.recognise(p) else p.with_name(p.name + self.suffix)

    def open(self, path: str | Path, config: Any, what: str) -> tuple[Path, dict[str, Any], Any]:
        """(model file, checked metadata, game) of the model ``path`` names, for playing it in
        ``config`` (None: its training game, :func:`relay_gym.models.envelope.trained_config`);
        ``ValueError`` naming ``what`` when the file does not exist."""
        from relay_gym.models.envelope import trained_config

        p = self.model_file(path)
        if not p.exists():
            raise ValueError(f"{what}: file {str(p)!r} does not exist")
        meta = self.code.read_metadata(p)
        return p, meta, trained_config(meta) if config is None else config

    def read_metadata(self, path: str | Path) -> dict[str, Any]:
        """The checked metadata of a model file (``ValueError``)."""
        return self.code.read_metadata(self.model_file(path))

    def load(self, path: str | Path, config: Any, deterministic: bool, seed: int | None) -> Any:
        """The model as a BatchPolicy for ``config`` (None: its training game)."""
        return self.code.load_policy(path, config, deterministic=deterministic, seed=seed)

    def describe(self, meta: dict[str, Any]) -> str:
        """One line about a model from its metadata."""
        return self.code.describe(meta)


FORMATS: tuple[ModelFormat, ...] = (
    # before "torch model": a set model's .set.pt also ends in .pt
    ModelFormat("set model", ".set.pt", "relay_gym.models.set_model"),
    ModelFormat("torch model", ".pt", "relay_gym.models.torch_actor"),
    ModelFormat("sb3 model", ".zip", "relay_gym.models.sb3"),
)
#: The policy kinds of the model formats, and their files' suffixes.
MODEL_KINDS = tuple(f.name for f in FORMATS)
SUFFIXES = tuple(f.suffix for f in FORMATS)


def meta_path(path: str | Path) -> Path:
    """The metadata beside a model file: its last suffix replaced by ``.meta.json``
    (``m.zip`` -> ``m.meta.json``, ``m.pt`` -> ``m.meta.json``, ``m.set.pt`` ->
    ``m.set.meta.json``); a name without a model suffix gets ``.meta.json`` added."""
    p = Path(path)
    if format_of_file(p) is not None:
        return p.with_name(p.name[: -len(p.suffix)] + ".meta.json")
    return p.with_name(p.name + ".meta.json")


def file_sha256(path: str | Path) -> str:
    """The sha256 (hex) of a file's bytes: the identity relay-eval records for a model file and
    its metadata, and that relay-sweep checks an evaluation against."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def run_model_files() -> tuple[str, ...]:
    """The names of a run folder's final and best models of every format and of their metadata
    (what a new run removes from a folder it replaces)."""
    names = [f"{stem}{f.suffix}" for stem in run_folder.RUN_MODEL_STEMS for f in FORMATS]
    return tuple(dict.fromkeys(n for name in names for n in (name, meta_path(name).name)))


def format_named(name: str) -> ModelFormat:
    """The format of a policy kind name (``ValueError`` if none)."""
    for fmt in FORMATS:
        if fmt.name == name:
            return fmt
    raise ValueError(f"model format: got {name!r}; allowed: {', '.join(MODEL_KINDS)}")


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
    """``file`` (named directly), ``final_model``, ``best_model``, ``checkpoint`` or
    ``rl-zoo3``."""


def _metadata_reads(path: Path) -> bool:
    fmt = format_of_file(path)
    try:
        return fmt is not None and bool(fmt.code.read_metadata(path))
    except ValueError:
        return False


def run_folder_model(
    path: str | Path, announce: bool = True, model: str | None = None
) -> FoundModel | None:
    """The model a relay-train run folder is played by
    (:func:`relay_gym.models.run_folder.resolve_run_folder` over every format; ``model``:
    ``final_model`` or ``best_model`` alone), or None."""
    suffixes = tuple(f.suffix for f in FORMATS)  # read at call time: a registered format counts
    found = run_folder.resolve_run_folder(path, suffixes, _metadata_reads, announce, model)
    if found is None:
        return None
    fmt = format_of_file(found[0])
    assert fmt is not None
    return FoundModel(found[0], fmt, found[1])


def find_model(
    name: str | Path, announce: bool = True, run_model: str | None = None
) -> FoundModel | None:
    """The model a ``--policy`` name denotes: a file with a format's suffix (it need not
    exist yet: loading says so), a relay-train run folder (:func:`run_folder_model`, its
    ``run_model`` when given: ``final_model`` or ``best_model``), or an rl-zoo3 run folder
    (SB3); None for anything else."""
    from relay_gym.models.zoo import is_zoo_run_folder, zoo_model_file

    text = str(name)
    fmt = format_of_file(text)
    if fmt is not None:
        return FoundModel(Path(text), fmt)
    p = Path(text)
    if not p.is_dir():
        return None
    if is_zoo_run_folder(p):
        return FoundModel(zoo_model_file(p), format_named("sb3 model"), "rl-zoo3")
    return run_folder_model(p, announce, run_model)


def load_model(
    name: str | Path, config: Any = None, deterministic: bool = True, seed: int | None = 0
) -> Any:
    """The model ``name`` denotes (:func:`find_model`) as a BatchPolicy; ``ValueError``."""
    found = find_model(name)
    if found is None:
        raise ValueError(f"--policy: {str(name)!r} is not a model file or a run folder")
    return found.format.load(found.path, config, deterministic, seed)


def model_metadata(name: str | Path, run_model: str | None = None) -> dict[str, Any]:
    """The checked metadata of the model ``name`` denotes (:func:`find_model`; ``ValueError``);
    for an rl-zoo3 run folder, the fields the harness reads from its files."""
    found = find_model(name, announce=False, run_model=run_model)
    if found is None:
        raise ValueError(f"{str(name)!r} is not a model file or a run folder with a model")
    if found.which == "rl-zoo3":
        from relay_gym.models.zoo import zoo_metadata

        return zoo_metadata(found.path.parent)
    return found.format.read_metadata(found.path)


def describe_model(name: str | Path) -> str:
    """One line about the model ``name`` denotes, from its metadata (``ValueError``)."""
    found = find_model(name)
    if found is None:
        raise ValueError(f"{str(name)!r} is not a model file or a run folder with a model")
    return f"{found.path}: {found.format.describe(found.format.read_metadata(found.path))}"
