"""Learning curves of relay-train run folders from their TensorBoard logs
(``relay-eval plot learning-curve RUN_DIR ...``).

Four panels: the periodic evaluation's ``eval/V_over_baseline`` (paired with the baseline on the
held-out states) and ``eval/success_rate``, each against game steps and against wall-clock
minutes since the run's first logged event (a resumed run's pause is included). Game steps are
TensorBoard's step divided by ``config.yaml``'s ``tb_steps_per_game_step`` (K for SB3 in the slot
view, which counts one step per drone slot; 1 otherwise), which relay-train records from its
framework registry; for run folders written before it did, the same rule from the settings.

This module reads run folders' files only: it imports neither the trainers nor their frameworks,
only the algorithm registry (:mod:`relay_gym.training.algorithms`, which imports no training
library) for the SB3 names (``relay-eval plot learning-curve`` and ``relay-sweep`` use it).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

CURVE_TAGS = ("eval/V_over_baseline", "eval/success_rate")


@dataclass(frozen=True)
class Curve:
    """One scalar of one run: game steps, minutes since the start, values."""

    steps: np.ndarray
    minutes: np.ndarray
    values: np.ndarray


def slots_per_game_step(run: Path) -> int:
    """TensorBoard steps per game step of a run folder (module docstring), from config.yaml;
    1 when it has none."""
    cfg_path = Path(run) / "config.yaml"
    if not cfg_path.exists():
        return 1
    doc = yaml.safe_load(cfg_path.read_text()) or {}
    recorded = doc.get("tb_steps_per_game_step")
    if isinstance(recorded, int) and recorded >= 1:
        return recorded
    from relay_gym.training.algorithms import algorithm_names

    settings = doc.get("settings") or {}
    sb3 = algorithm_names("sb3")  # config.yaml files without tb_steps_per_game_step
    if settings.get("view") == "slot" and str(settings.get("algo", "")).lower() in sb3:
        return int(settings.get("agents", 1))
    return 1


def read_curves(run: str | os.PathLike, tags: tuple[str, ...] = CURVE_TAGS) -> dict[str, Curve]:
    """The scalars ``tags`` of the run folder ``run`` (all its TensorBoard event files)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run = Path(run)
    files = sorted((run / "tb").rglob("events.out.tfevents.*")) if (run / "tb").is_dir() else []
    if not files:
        raise ValueError(f"learning-curve: {str(run)!r} has no TensorBoard events under tb/")
    spg = slots_per_game_step(run)
    raw: dict[str, list[tuple[float, int, float]]] = {t: [] for t in tags}
    t0 = np.inf
    for f in files:
        ea = EventAccumulator(str(f), size_guidance={"scalars": 0})
        ea.Reload()
        for tag in ea.Tags()["scalars"]:
            events = ea.Scalars(tag)
            if events:
                t0 = min(t0, events[0].wall_time)
            if tag in raw:
                raw[tag] += [(e.wall_time, e.step, e.value) for e in events]
    out = {}
    for tag, rows in raw.items():
        if not rows:
            continue
        rows.sort(key=lambda r: r[1])
        arr = np.array(rows, dtype=np.float64)
        out[tag] = Curve(steps=arr[:, 1] / spg, minutes=(arr[:, 0] - t0) / 60.0, values=arr[:, 2])
    if not out:
        raise ValueError(f"learning-curve: {str(run)!r} logged none of {', '.join(tags)}")
    return out


def plot_learning_curves(
    runs: list[str | os.PathLike], out_stem: str | os.PathLike, labels: list[str] | None = None,
    target: float | None = 0.9,
) -> list[Path]:  # fmt: skip
    """Draw the four panels for ``runs`` and write ``out_stem.png`` and ``.pdf``; returns
    both paths."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if labels is not None and len(labels) != len(runs):
        raise ValueError(f"--labels: got {len(labels)} labels for {len(runs)} runs")
    curves = [read_curves(r) for r in runs]
    names = labels or [Path(r).name for r in runs]
    fig = Figure(figsize=(10.0, 6.4), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2)
    panels = [("eval/V_over_baseline", "V / V_baseline (held-out)", target),
              ("eval/success_rate", "success (held-out)", None)]  # fmt: skip
    for row, (tag, ylabel, hline) in enumerate(panels):
        for col, (xname, xlabel) in enumerate([("steps", "game steps"),
                                               ("minutes", "wall-clock minutes")]):  # fmt: skip
            ax = axes[row][col]
            for name, c in zip(names, curves, strict=True):
                if tag in c:
                    ax.plot(getattr(c[tag], xname), c[tag].values, marker=".", label=name)
            if hline is not None:
                ax.axhline(hline, color="grey", linestyle="--", linewidth=0.8)
            if tag == "eval/V_over_baseline":
                ax.set_ylim(bottom=max(ax.get_ylim()[0], -0.5))
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("relay-train learning curves (evaluation at C_time = 1.5, paired with the "
                 "baseline)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    stem = Path(out_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_name(f"{stem.name}.{fmt}") for fmt in ("png", "pdf")]
    for path in paths:
        fig.savefig(path)
    return paths
