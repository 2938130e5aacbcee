"""One writer per folder (relay-eval's, relay-train's, relay-sweep's): an exclusive lock on a
lock file in it (``DIR/relay-eval.lock`` for relay-eval).

A ``relay-eval`` run takes the lock before it reads ``run.json`` and keeps it until it has written
``summary.csv``. A second run on the same folder is refused at once (no waiting) with a
``ValueError`` naming the folder and the process that holds it. The lock is an operating-system
advisory lock (``fcntl.flock``) on the open file, so it is released whenever its holder ends, also
when it is killed: a stale lock file never blocks a folder. The file itself is left in place
(removing it would let two runs lock two different files of the same name).

POSIX only (``fcntl``); where ``fcntl`` is missing the lock is a no-op and the folder is not
protected.
"""

from __future__ import annotations

import os
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None  # type: ignore[assignment]

LOCK_NAME = "relay-eval.lock"


#: The refusal of relay-eval's lock ({folder}: the folder, {pid}: the holder's).
EVAL_REFUSAL = (
    "{folder}: another relay-eval (pid {pid}) is writing to this folder; wait until it ends or "
    "use another --out"
)


class FolderLock:
    """The exclusive lock of a folder, held from :meth:`acquire` to :meth:`release`.

    ``lock_name`` is the lock file's name in the folder (relay-eval's by default; relay-train and
    relay-sweep use their own), ``refusal`` the message of the ``ValueError`` a second holder
    gets, formatted with ``folder`` and ``pid`` (the holder's process id, as the file says)."""

    def __init__(
        self, folder: str | os.PathLike, lock_name: str = LOCK_NAME, refusal: str = EVAL_REFUSAL
    ) -> None:
        self.folder = Path(folder)
        self.path = self.folder / lock_name
        self.refusal = refusal
        self._fh = None

    @property
    def held(self) -> bool:
        return self._fh is not None

    def acquire(self) -> FolderLock:
        """Take the lock; ``ValueError`` if another process (or another open of it) holds it."""
        if self._fh is not None:
            return self
        fh = open(self.path, "a+")
        if fcntl is not None:
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.seek(0)
                holder = fh.read().strip() or "unknown"
                fh.close()
                raise ValueError(self.refusal.format(folder=self.folder, pid=holder)) from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        self._fh = fh
        return self

    def release(self) -> None:
        """Give the lock back (closing the file releases it)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
