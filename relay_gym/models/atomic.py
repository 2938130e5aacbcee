"""The one atomic save of every model and metadata file (and of relay-train's own files).

A file is written to its **partial name** beside it (:func:`partial_path`: ``NAME.partial`` with
the last suffix kept, ``step_1.zip`` -> ``step_1.partial.zip``, ``m.set.pt`` ->
``m.set.partial.pt``) and renamed onto its name, so readers see the old file or the new one, never
a part: a full disk or a kill during a save leaves the previous file and, at worst, a
``*.partial*`` file that relay-train's clean-up of a run folder removes (it removes every file
whose name contains ``.partial``).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

#: What every partial name contains (the run folder's clean-up looks for it).
PARTIAL_MARK = ".partial"


def partial_path(path: str | os.PathLike) -> Path:
    """Where a save writes before the rename: ``NAME.partial`` with the last suffix kept last
    (SB3 adds ``.zip`` to a name without it)."""
    p = Path(path)
    return p.with_name(f"{p.stem}{PARTIAL_MARK}{p.suffix}")


def write_atomically(path: str | os.PathLike, write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp)`` to write the file at its partial name, then rename it onto ``path``
    (its folder made if missing); the partial file never outlives the call. Returns ``path``."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = partial_path(p)
    try:
        write(tmp)
        os.replace(tmp, p)
    finally:
        tmp.unlink(missing_ok=True)
    return p


def write_text_atomically(path: str | os.PathLike, text: str, fsync: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (:func:`write_atomically`); with ``fsync`` the
    text is on the disk before the rename."""

    def write(tmp: Path) -> None:
        with open(tmp, "w") as fh:
            fh.write(text)
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())

    return write_atomically(path, write)
