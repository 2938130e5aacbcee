"""Stopping a relay-train run: the first SIGINT / SIGTERM / SIGHUP asks the training loop to
write a checkpoint and exit; a second one stops at once. And the progress bar in game steps."""

from __future__ import annotations

import signal
import sys
from types import FrameType
from typing import Any

from tqdm import tqdm

#: The signals that ask a run to stop at its next checkpoint.
STOP_SIGNALS = tuple(
    getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)
)


class GracefulStop:
    """Context manager: the first SIGINT / SIGTERM / SIGHUP sets :attr:`signal` (the training loop
    writes a checkpoint and exits); a second one raises :class:`StopNow` at once (relay-train
    then records the run as interrupted at its newest checkpoint). After a stop request, the
    context's exit leaves SIGINT and SIGTERM ignored: the process is exiting."""

    def __init__(self) -> None:
        self.signal: int | None = None
        self._old: dict[int, Any] = {}

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if self.signal is not None:
            raise StopNow(signum)
        self.signal = signum
        print(f"\nrelay-train: got signal {signum}; writing a checkpoint, then exiting (a "
              "second signal stops at once)", file=sys.stderr)  # fmt: skip

    @property
    def requested(self) -> bool:
        return self.signal is not None

    def __enter__(self) -> GracefulStop:
        for sig in STOP_SIGNALS:
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: no handlers
                pass
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            # after a stop request the process is on its way out with its checkpoint written:
            # a later signal is ignored (not a KeyboardInterrupt in the interpreter's exit)
            signal.signal(sig, signal.SIG_IGN if self.signal is not None else old)
        self._old.clear()


class StopNow(KeyboardInterrupt):
    """A second SIGINT / SIGTERM: stop without a checkpoint."""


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
