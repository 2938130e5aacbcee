"""Stand-ins for relay-train and relay-eval that write only the files relay-sweep reads, fast.

    python tests/sweep_stub.py train --out RUN --steps N [--resume] ...   (relay-train's flags)
    python tests/sweep_stub.py eval --out EVAL ...                        (run in OUT)

``train`` follows relay-train's folder rules: without ``--resume`` it replaces a run that has no
checkpoint (config.yaml, no ``checkpoints/step_*``) and refuses a folder of other files; it
writes config.yaml, then a checkpoint ``checkpoints/step_<n>.zip`` every ``STUB_STEP_S`` seconds
(env, default 0) for n = 1..N, and status.json ``finished`` with final_model.zip (its bytes
name the run folder, the seed and the steps); config.yaml records ``settings.steps``. On
SIGTERM it writes status ``interrupted`` and exits 130, as relay-train does after its
checkpoint. ``eval`` (run in OUT, as relay-sweep runs relay-eval)
writes EVAL/run.json (the policy's model file and its sha256, as relay-eval records them),
EVAL/results.csv (a line per state of ``--n-states`` at each ``--agents`` K for the policy and
the baseline, V = idx / 10 for the policy, 0.05 + idx / 10 for the baseline) and
EVAL/summary.csv (a row per (scenario, K, policy) with its n). Every invocation appends its
argv as one JSON line to ``STUB_LOG`` (env) when set. ``STUB_FAIL`` (env): a path whose
existence makes ``train`` fail with exit status 3 (and which it removes, so the next try
passes) when it holds "once", every time otherwise; "kill once": ``train`` kills itself with
SIGKILL, once. Used by tests/test_sweep*.py and
benchmarks/bench_sweep.py (the scheduler's own overhead per cell).
"""

from __future__ import annotations

import hashlib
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
    if fail and Path(fail).exists() and Path(fail).read_text().strip() == "kill once":
        Path(fail).unlink()
        os.kill(os.getpid(), signal.SIGKILL)  # as the out-of-memory killer would
    if fail and Path(fail).exists():
        once = Path(fail).read_text().strip() == "once"
        if once:
            Path(fail).unlink()
        print(f"stub relay-train: failing on purpose ({'once' if once else 'always'})")
        return 3
    if not resume and out.exists() and any(out.iterdir()):
        if not (out / "config.yaml").exists():
            print(f"stub relay-train: error: {out} already holds files that are not a run")
            return 2
        if any(p.name.count(".") == 1 for p in (out / "checkpoints").glob("step_*.zip")):
            print(f"stub relay-train: error: {out} holds a started run; use --resume")
            return 2
        for p in sorted(out.rglob("*"), reverse=True):  # a run without a checkpoint: replaced
            p.rmdir() if p.is_dir() else p.unlink()
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(json.dumps({"settings": {"steps": steps}}) + "\n")
    done = [int(p.stem.split("_")[1]) for p in (out / "checkpoints").glob("step_*.zip")
            if p.name.count(".") == 1]  # fmt: skip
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
    (out / "final_model.zip").write_text(f"stub model {out} {_flag(argv, '--seed')} {steps}\n")
    (out / "status.json").write_text(json.dumps({"state": "finished", "game_steps": steps}))
    return 0


COLUMNS = "idx,K,scenario,policy,R,success,T_del,D_tot,V,budget"


def _values(argv: list[str], name: str) -> list[str]:
    i = argv.index(name) + 1
    out = []
    while i < len(argv) and not argv[i].startswith("--"):
        out.append(argv[i])
        i += 1
    return out


def evaluate(argv: list[str]) -> int:
    out = Path(_flag(argv, "--out"))
    policy = _flag(argv, "--policy")
    scenario = _flag(argv, "--scenario")
    n = int(_flag(argv, "--n-states", "10"))
    ks = [int(k) for k in _values(argv, "--agents")]
    model = Path(policy) / "final_model.zip"
    if not model.is_file():
        print(f"stub relay-eval: error: {model} missing")
        return 2
    out.mkdir(parents=True, exist_ok=True)
    sha = hashlib.sha256(model.read_bytes()).hexdigest()
    run = {"identity": {}, "policies": {policy: {"kind": "sb3 model", "path":
           str(model.resolve()), "sha256": sha, "meta_sha256": None}}}  # fmt: skip
    (out / "run.json").write_text(json.dumps(run))
    lines, summary = [COLUMNS], ["scenario,K,policy,n"]
    for K in ks:
        for label, offset in (("baseline", 0.05), (policy, 0.0)):
            for i in range(n):
                lines.append(f"{i},{K},{scenario},{label},1.5,1,10,1.0,{offset + i / 10!r},4.0")
            summary.append(f"{scenario},{K},{label},{n}")
    (out / "results.csv").write_text("\n".join(lines) + "\n")
    (out / "summary.csv").write_text("\n".join(summary) + "\n")
    return 0


def main(argv: list[str]) -> int:
    _log(argv)
    return train(argv[1:]) if argv[0] == "train" else evaluate(argv[1:])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
