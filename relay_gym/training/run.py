"""Run folders of ``relay-train``, shared by every framework's trainer.

Layout of ``RUN_DIR``::

    config.yaml               everything needed to run it again (settings, command, versions)
    tb/                       TensorBoard event files (one run, continued by --resume)
    checkpoints/step_<N>.zip  checkpoints every ``checkpoint_every`` game steps (+ .meta.json;
                              ``.pt`` actors for TorchRL algorithms)
    best_model.zip            the best model by evaluation V on the held-out states (+ .meta.json)
    final_model.zip           the model at the end of training (+ .meta.json)
    status.json               {"state": "running" | "interrupted" | "finished", "game_steps": N}

:class:`RunFolder` refuses to reuse a folder that holds a run unless ``resume`` (a finished run is
never overwritten: continue it with ``--resume`` and a larger ``--steps``, or use a new folder).
:class:`GracefulStop` turns SIGINT and SIGTERM into a flag the training loop polls, so it can
write a checkpoint before it exits. :class:`StepBar` is the progress bar in game steps.
"""

from __future__ import annotations

import json
import platform
import re
import signal
import sys
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from types import FrameType
from typing import Any

import yaml
from tqdm import tqdm

_CKPT = re.compile(r"^step_(\d+)\.(?:zip|pt)$")  # SB3 models, TorchRL actors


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


class RunFolder:
    """The files of one training run (module docstring)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.config_path = self.path / "config.yaml"
        self.tb = self.path / "tb"
        self.checkpoints = self.path / "checkpoints"
        self.final_model = self.path / "final_model.zip"
        self.best_model = self.path / "best_model.zip"
        self.status_path = self.path / "status.json"

    # ------------------------------------------------------------------ life cycle
    def prepare(self, resume: bool) -> None:
        """Check the folder can be used (``ValueError`` otherwise) and create it."""
        if resume:
            if not self.config_path.exists():
                raise ValueError(
                    f"--resume: {str(self.path)!r} holds no run (no config.yaml); "
                    "start it without --resume"
                )
        elif self.final_model.exists() or self.status().get("state") == "finished":
            raise ValueError(
                f"--out {str(self.path)!r} holds a finished run; continue it with --resume "
                "(and a larger --steps) or choose a new folder"
            )
        elif self.path.exists() and any(self.path.iterdir()):
            raise ValueError(
                f"--out {str(self.path)!r} already holds files (a started run?); continue it "
                "with --resume or choose a new folder"
            )
        self.path.mkdir(parents=True, exist_ok=True)
        self.checkpoints.mkdir(exist_ok=True)

    def write_config(self, settings: Mapping[str, Any], argv: list[str]) -> None:
        """Write config.yaml: the settings, the command line and the package versions."""
        doc = {"settings": dict(settings), "command": ["relay-train", *argv],
               "versions": package_versions()}  # fmt: skip
        self.config_path.write_text(yaml.safe_dump(doc, sort_keys=False))

    def read_config(self) -> dict[str, Any]:
        """The mapping in config.yaml (``settings``, ``command``, ``versions``)."""
        return yaml.safe_load(self.config_path.read_text())

    def status(self) -> dict[str, Any]:
        if not self.status_path.exists():
            return {}
        return json.loads(self.status_path.read_text())

    def set_status(self, state: str, game_steps: int, **extra: Any) -> None:
        data = {"state": state, "game_steps": int(game_steps), **extra}
        self.status_path.write_text(json.dumps(data, indent=2) + "\n")

    # ------------------------------------------------------------------ checkpoints
    def checkpoint_path(self, game_steps: int) -> Path:
        return self.checkpoints / f"step_{int(game_steps):012d}.zip"

    def latest_checkpoint(self) -> tuple[Path, int] | None:
        """(path, game steps) of the newest checkpoint, or None."""
        found = []
        if self.checkpoints.is_dir():
            for p in self.checkpoints.iterdir():
                m = _CKPT.match(p.name)
                if m:
                    found.append((int(m.group(1)), p))
        if not found:
            return None
        steps, path = max(found)
        return path, steps


def check_resume_settings(saved: Mapping[str, Any], requested: Mapping[str, Any]) -> None:
    """``ValueError`` when a resumed run is asked for another algorithm, game or view."""
    for key in ("algo", "scenario", "agents", "view", "critic", "action_type"):
        if saved.get(key) != requested.get(key):
            raise ValueError(
                f"--resume: the run in this folder has {key}={saved.get(key)!r}, the command "
                f"asks for {requested.get(key)!r}; resume with the same options or use a new "
                "folder"
            )


class GracefulStop:
    """Context manager: SIGINT / SIGTERM set :attr:`signal` instead of killing the process."""

    def __init__(self) -> None:
        self.signal: int | None = None
        self._old: dict[int, Any] = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signal is not None:  # a second signal: give up at once
            raise KeyboardInterrupt
        self.signal = signum
        print(f"\nrelay-train: got signal {signum}; writing a checkpoint, then exiting",
              file=sys.stderr)  # fmt: skip

    @property
    def requested(self) -> bool:
        return self.signal is not None

    def __enter__(self) -> GracefulStop:
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: no handlers
                pass
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


class StepBar:
    """A tqdm bar in game steps (a no-op when disabled)."""

    def __init__(self, total: int, initial: int, enabled: bool) -> None:
        self._bar = (
            tqdm(
                total=total,
                initial=initial,
                unit="step",
                unit_scale=True,
                desc="relay-train",
                dynamic_ncols=True,
            )  # fmt: skip
            if enabled
            else None
        )
        self._n = initial

    def update_to(self, n: int) -> None:
        if self._bar is not None and n > self._n:
            self._bar.update(n - self._n)
        self._n = max(self._n, n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
