"""Stand-ins for relay-train and relay-eval that write only the files relay-sweep reads, fast.

    python tests/sweep_stub.py train --out RUN --steps N [--resume] ...   (relay-train's flags)
    python tests/sweep_stub.py eval --out EVAL ...                        (run in OUT)

``train`` refuses a non-empty folder without ``--resume`` (as relay-train does), writes
config.yaml, then a checkpoint ``checkpoints/step_<n>.zip`` every ``STUB_STEP_S`` seconds (env,
default 0) for n = 1..N, and status.json ``finished`` with final_model.zip. On SIGTERM it writes
status ``interrupted`` and exits 130, as relay-train does after its checkpoint. ``eval`` writes
EVAL/summary.csv. Every invocation appends its argv as one JSON line to ``STUB_LOG`` (env) when
set. ``STUB_FAIL`` (env): a path whose existence makes ``train`` fail with exit status 3 (and
which it removes, so the next try passes) when it holds "once", every time otherwise. Used by
tests/test_sweep.py and benchmarks/bench_sweep.py (the scheduler's own overhead per cell).
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path


def _flag(argv: list[str], name: str, default: str | None = None) -> str | None:
    return argv[argv.index(name) + 1] if name in argv else default


def _log(argv: list[str]) -> None:
    path = os.environ.get("STUB_LOG")
    if path:
        with open(path, "a") as fh:
            fh.write(json.dumps(argv) + "\n")


def train(argv: list[str]) -> int:
    out = Path(_flag(argv, "--out"))
    steps = int(_flag(argv, "--steps", "1"))
    resume = "--resume" in argv
    fail = os.environ.get("STUB_FAIL")
    if fail and Path(fail).exists():
        once = Path(fail).read_text().strip() == "once"
        if once:
            Path(fail).unlink()
        print(f"stub relay-train: failing on purpose ({'once' if once else 'always'})")
        return 3
    if not resume and out.exists() and any(out.iterdir()):
        print(f"stub relay-train: error: {out} already holds files")
        return 2
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text("settings: {}\n")
    done = [int(p.stem.split("_")[1]) for p in (out / "checkpoints").glob("step_*.zip")]
    start = max(done, default=0)
    stopped = []
    signal.signal(signal.SIGTERM, lambda s, f: stopped.append(s))
    pause = float(os.environ.get("STUB_STEP_S", "0"))
    for n in range(start + 1, steps + 1):
        if stopped:
            (out / "status.json").write_text(json.dumps({"state": "interrupted"}))
            return 130
        time.sleep(pause)
        (out / "checkpoints" / f"step_{n:012d}.zip").write_text("")
    (out / "final_model.zip").write_text("")
    (out / "status.json").write_text(json.dumps({"state": "finished", "game_steps": steps}))
    return 0


def evaluate(argv: list[str]) -> int:
    out = Path(_flag(argv, "--out"))
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.csv").write_text("scenario,K,policy\n")
    return 0


def main(argv: list[str]) -> int:
    _log(argv)
    return train(argv[1:]) if argv[0] == "train" else evaluate(argv[1:])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
