"""Run folders of ``relay-train``, shared by every framework's trainer.

Their layout (:data:`RUN_FILES`: ``config.yaml``, ``relay-train.lock``, ``status.json``, ``tb/``,
``checkpoints/step_<N>.<suffix>`` and ``checkpoint_<N>.pt``, ``best_model.<suffix>``,
``final_model.<suffix>``) is on docs/formats.md. N is written with 12 digits; folders written
before (BenchMARL's ``checkpoint_<N>.pt`` without them) still resume.

States (``status.json``): ``running`` (a writer holds the lock; a ``running`` folder whose lock
is free was killed), ``interrupted`` (SIGINT / SIGTERM / SIGHUP: a checkpoint was written),
``failed`` (an error while training; the message is in ``error``), ``finished``.

What a command may do with a folder (:meth:`RunFolder.check_new`): empty or missing, a new run;
a run without a checkpoint (failed or stopped before its first), a new run replaces it (its
known files are removed) and ``--resume`` restarts it from step 0 with its saved settings; a run
with a checkpoint, only ``--resume``; a finished run is never overwritten (``--resume`` with a
longer ``--steps`` continues it); a file, or a folder of other files, is refused.

Every file is written atomically (to ``NAME.partial``, then renamed), so a full disk or a kill
during a save leaves the previous file, never a truncated one. One writer per folder:
:meth:`RunFolder.lock` takes the harness's advisory lock
(:class:`relay_gym.models.folder_lock.FolderLock`) on ``relay-train.lock``; a second writer is
refused at once.
"""

from __future__ import annotations

import json
import os
import platform
import re
import shutil
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

import yaml

from relay_gym.models.folder_lock import FolderLock
from relay_gym.models.run_folder import checkpoint_name, read_status

LOCK_NAME = "relay-train.lock"
#: Checkpoint file names: ``step_<N>.zip`` (SB3), ``step_<N>.pt`` (exported actors),
#: ``step_<N>.set.pt`` (set actors), ``checkpoint_<N>.pt`` (BenchMARL's experiment state, the
#: set trainer's training state).
CHECKPOINT_NAMES = re.compile(r"^(step|checkpoint)_(\d+)\.(zip|pt|set\.pt)$")
#: The files and folders of a run (what a new run removes from a folder it replaces).
RUN_FILES = ("config.yaml", "status.json", "tb", "checkpoints", "best_model.zip",
             "best_model.pt", "best_model.meta.json", "final_model.zip", "final_model.pt",
             "final_model.meta.json", "best_model.set.pt", "best_model.set.meta.json",
             "final_model.set.pt", "final_model.set.meta.json", "set_config.yaml",
             LOCK_NAME)  # fmt: skip
STATES = ("running", "interrupted", "failed", "finished")

#: Packages whose versions config.yaml records (missing ones are left out).
VERSIONED_PACKAGES = ("relay-gym", "stable-baselines3", "sb3-contrib", "rl_zoo3", "torch",
                      "numpy", "gymnasium", "torchrl", "benchmarl")  # fmt: skip


def package_versions(names: tuple[str, ...] = VERSIONED_PACKAGES) -> dict[str, str]:
    """Installed versions of the packages a run depends on (missing ones left out)."""
    out = {"python": platform.python_version()}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def partial_path(path: Path) -> Path:
    """Where :func:`atomic_write_text` and the savers write before the rename: ``NAME`` ->
    ``NAME.partial`` with the suffix kept last (``step_1.zip`` -> ``step_1.partial.zip``, as
    SB3 adds ``.zip`` to a name without it)."""
    return path.with_name(f"{path.stem}.partial{path.suffix}")


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename (never half-written)."""
    p = Path(path)
    tmp = partial_path(p)
    try:
        tmp.write_text(text)
        os.replace(tmp, p)
    finally:
        tmp.unlink(missing_ok=True)


#: relay-train's refusal of a second writer ({folder}: the run folder, {pid}: the holder's).
TRAIN_REFUSAL = (
    "--out '{folder}': another relay-train (pid {pid}) is writing to this run folder; wait until "
    "it ends or use another --out"
)


class TrainLock(FolderLock):
    """The harness's folder lock on ``RUN_DIR/relay-train.lock`` with relay-train's message."""

    def __init__(self, folder: str | os.PathLike) -> None:
        super().__init__(folder, LOCK_NAME, TRAIN_REFUSAL)


class RunFolder:
    """The files of one training run (module docstring)."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.config_path = self.path / "config.yaml"
        self.tb = self.path / "tb"
        self.checkpoints = self.path / "checkpoints"
        self.status_path = self.path / "status.json"
        self._lock: TrainLock | None = None

    def model_file(self, kind: str, suffix: str) -> Path:
        """``RUN_DIR/<kind>_model<suffix>`` (kind: best | final; suffix: .zip | .pt)."""
        return self.path / f"{kind}_model{suffix}"

    # ------------------------------------------------------------------ reading
    def exists(self) -> bool:
        return self.path.exists()

    def status(self) -> dict[str, Any]:
        """``status.json`` (empty when missing or unreadable)."""
        return read_status(self.path)

    def read_config(self) -> dict[str, Any]:
        """config.yaml's mapping; ``ValueError`` when missing, empty or corrupt."""
        from relay_gym.training.settings import yaml_load

        name = str(self.config_path)
        try:
            text = self.config_path.read_text()
        except FileNotFoundError:
            raise ValueError(
                f"--resume: {str(self.path)!r} holds no run (no config.yaml); start it "
                "without --resume"
            ) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ValueError(f"{name!r}: cannot read it ({exc})") from None
        try:
            data = yaml_load(text)
        except yaml.YAMLError as exc:
            msg = str(exc).replace("\n", " ")
            raise ValueError(f"{name!r} is corrupt (not YAML: {msg})") from None
        if not isinstance(data, dict) or not isinstance(data.get("settings"), dict):
            raise ValueError(f"{name!r} is corrupt or empty (no 'settings' mapping)")
        return data

    def checkpoint_files(
        self, prefix: str = "step", suffix: str = ".zip"
    ) -> list[tuple[int, Path]]:
        """(game steps, path) of the checkpoints named ``<prefix>_<N><suffix>``, newest first."""
        found = []
        if self.checkpoints.is_dir():
            for p in self.checkpoints.iterdir():
                m = CHECKPOINT_NAMES.match(p.name)
                if m and m.group(1) == prefix and "." + m.group(3) == suffix:
                    found.append((int(m.group(2)), p))
        return sorted(found, reverse=True)

    def has_checkpoint(self) -> bool:
        """Whether any checkpoint file is in ``checkpoints/``."""
        return self.checkpoints.is_dir() and any(
            CHECKPOINT_NAMES.match(p.name) for p in self.checkpoints.iterdir()
        )

    def is_finished(self) -> bool:
        """Whether the run reached its length: status ``finished`` (or, without a status,
        a final model)."""
        state = self.status().get("state")
        if state is not None:
            return state == "finished"
        return any(self.model_file("final", s).exists() for s in (".zip", ".pt"))

    # ------------------------------------------------------------------ checks (no writes)
    def check_new(self) -> bool:
        """Whether a new run may start here (module docstring); ``True`` when an earlier run
        without a checkpoint is to be replaced. ``ValueError`` otherwise. Writes nothing."""
        p = self.path
        if p.exists() and not p.is_dir():
            raise ValueError(f"--out {str(p)!r} is a file, not a run folder")
        if not p.exists() or not any(p.iterdir()):
            return False
        if not self.config_path.exists():
            if all(q.name in RUN_FILES or ".partial" in q.name for q in p.iterdir()):
                return True  # the remains of a start cut off before config.yaml: replaced
            raise ValueError(
                f"--out {str(p)!r} already holds files that are not a relay-train run; choose "
                "a new folder"
            )
        if self.is_finished():
            raise ValueError(
                f"--out {str(p)!r} holds a finished run; continue it with --resume and a "
                "longer --steps, or choose a new folder"
            )
        if self.has_checkpoint():
            raise ValueError(
                f"--out {str(p)!r} holds a started run (with checkpoints); continue it with "
                "--resume or choose a new folder"
            )
        return True  # a run that never reached its first checkpoint: replaced

    def check_writable(self) -> None:
        """``ValueError`` when the folder (or the nearest existing parent) is not writable."""
        p = self.path
        while not p.exists():
            if p.parent == p:
                break
            p = p.parent
        if p.exists() and not p.is_dir():
            raise ValueError(f"--out {str(self.path)!r}: {str(p)!r} is a file, not a folder")
        if p.exists() and not os.access(p, os.W_OK | os.X_OK):
            raise ValueError(f"--out {str(self.path)!r}: {str(p)!r} is not writable")

    # ------------------------------------------------------------------ writing
    def lock(self) -> TrainLock:
        """Create the folder and take its lock (``ValueError`` if another writer holds it)."""
        self.path.mkdir(parents=True, exist_ok=True)
        lock = TrainLock(self.path).acquire()
        self._lock = lock
        return lock

    def unlock(self) -> None:
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    def clear(self) -> None:
        """Remove the files of an earlier run (:data:`RUN_FILES`, the lock file excepted)."""
        for name in RUN_FILES:
            if name == LOCK_NAME:
                continue
            target = self.path / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()

    def write_config(self, doc: Mapping[str, Any]) -> None:
        """Write config.yaml (atomically)."""
        atomic_write_text(self.config_path, yaml.safe_dump(dict(doc), sort_keys=False))

    def new_config(self, settings: Any, sources: Mapping[str, Any], argv: list[str],
                   framework: str) -> dict[str, Any]:  # fmt: skip
        """config.yaml's mapping for a new run."""
        return {"settings": settings.to_dict(), "framework": framework,
                "sources": dict(sources), "command": ["relay-train", *argv],
                "versions": package_versions(), "resumes": []}  # fmt: skip

    def set_status(self, state: str, game_steps: int, **extra: Any) -> None:
        """Write status.json (atomically): ``state``, ``game_steps`` and ``extra``."""
        if state not in STATES:
            raise ValueError(f"status: got {state!r}; allowed: {', '.join(STATES)}")
        data = {"state": state, "game_steps": int(game_steps), **extra}
        atomic_write_text(self.status_path, json.dumps(data, indent=2) + "\n")

    def prepare_dirs(self) -> None:
        self.checkpoints.mkdir(parents=True, exist_ok=True)
        self.tb.mkdir(parents=True, exist_ok=True)

    def remove_partial_files(self) -> None:
        """Remove ``*.partial*`` files left by a save that was cut off."""
        for folder in (self.path, self.checkpoints):
            if folder.is_dir():
                for p in folder.iterdir():
                    if ".partial" in p.name and p.is_file():
                        p.unlink()

    def set_aside(self, path: Path) -> Path:
        """Rename a checkpoint that does not load to ``<name>.broken`` (and its metadata)."""
        target = path.with_name(path.name + ".broken")
        os.replace(path, target)
        meta = path.with_name(path.name.rsplit(".", 1)[0] + ".meta.json")
        if meta.exists():
            os.replace(meta, meta.with_name(meta.name + ".broken"))
        return target

    def checkpoint_path(self, game_steps: int, suffix: str = ".zip") -> Path:
        """The checkpoint model at ``game_steps`` (the name relay-eval finds it by:
        :func:`relay_gym.models.run_folder.checkpoint_name`)."""
        return self.checkpoints / checkpoint_name(game_steps, suffix)

    def purge_events_after(self, step: int) -> int:
        """Drop the TensorBoard events logged after ``step`` (TensorBoard's own step unit) from
        every event file under ``tb/``, so a resumed run's curves do not overlap the part that
        was cut off; returns the number of events dropped. Each file is rewritten atomically."""
        from tensorboard.backend.event_processing.event_file_loader import RawEventFileLoader
        from tensorboard.compat.proto import event_pb2
        from tensorboard.summary.writer.record_writer import RecordWriter

        dropped = 0
        if not self.tb.is_dir():
            return 0
        for f in sorted(self.tb.rglob("events.out.tfevents.*")):
            if ".partial" in f.name:
                continue
            keep, n_drop = [], 0
            for raw in RawEventFileLoader(str(f)).Load():
                ev = event_pb2.Event.FromString(raw)
                if ev.HasField("summary") and ev.step > step:
                    n_drop += 1
                else:
                    keep.append(raw)
            if n_drop:
                tmp = partial_path(f)
                with open(tmp, "wb") as fh:
                    writer = RecordWriter(fh)
                    for raw in keep:
                        writer.write(raw)
                    writer.flush()
                os.replace(tmp, f)
                dropped += n_drop
        return dropped
