"""The sweep's own records (``OUT/sweep.json``, each cell's ``.cell.json``), written atomically.

:func:`write_json` writes to ``NAME.tmp`` beside the file, flushes it to disk and renames it over
the file, so a reader sees the old record or the new one, never half of one. When the write
fails (a full disk, a quota, a read-only tree) the temporary file is removed and a
:class:`RecordError` says in one line which record could not be written and why; the old record
stays as it was.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any


class RecordError(OSError):
    """A record of the sweep could not be written (the message is one line)."""

    def __str__(self) -> str:
        return str(self.strerror)


def describe_os_error(exc: OSError) -> str:
    """``[Errno 28] No space left on device`` and the like, as one line (no path)."""
    if exc.errno is not None:
        return f"[Errno {exc.errno}] {exc.strerror or os.strerror(exc.errno)}"
    return str(exc).replace("\n", " ")


def write_json(path: Path, doc: Any) -> None:
    """Write ``doc`` as JSON to ``path`` atomically (module docstring); :class:`RecordError`
    when it cannot be written, with nothing half-written left behind."""
    tmp = path.with_name(path.name + ".tmp")
    text = json.dumps(doc, indent=2) + "\n"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise RecordError(exc.errno, f"cannot write the record {path}: "
                          f"{describe_os_error(exc)}") from None  # fmt: skip
