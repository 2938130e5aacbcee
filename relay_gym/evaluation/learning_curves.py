"""Learning curves of relay-train run folders from their TensorBoard logs
(``relay-eval plot learning-curve RUN_DIR ...``).

Four panels: the periodic evaluation's ``eval/V_over_baseline`` (paired with the baseline on the
held-out states) and ``eval/success_rate``, each against game steps and against wall-clock
minutes: relay-train's ``time/elapsed_s`` (since the run started, the warm start included, a
resumed run's pause left out), or for folders written before it was logged, the minutes since
the run's first event (a pause included). A warm-started run's step-0 evaluation
(:func:`warm_start_expert`) has a marker of its own, named in the legend. Game steps are
TensorBoard's step divided by :func:`relay_gym.models.run_folder.slots_per_game_step`. This
module reads run folders' files only and imports nothing of the trainers (``relay-eval plot
learning-curve`` and ``relay-sweep`` use it).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import yaml

from relay_gym.models.run_folder import read_status, slots_per_game_step

if TYPE_CHECKING:
    from matplotlib.figure import Figure

CURVE_TAGS = ("eval/V_over_baseline", "eval/success_rate")
ELAPSED_TAG = "time/elapsed_s"
#: The V panels' dashed line: 0.9 x the baseline's V, the level the issue-30 targets ask a learner
#: to reach (drawn with ``target``; its legend entry says what it is).
V_TARGET = 0.9


@dataclass(frozen=True)
class Curve:
    """One scalar of one run: game steps, minutes since the start, values."""

    steps: np.ndarray
    minutes: np.ndarray
    values: np.ndarray


def warm_start_expert(run: str | os.PathLike) -> str | None:
    """The expert a run folder's model imitated before learning (``"planner"``, ``"baseline"``),
    from status.json's or config.yaml's warm-start record or config.yaml's ``settings.warm_start``;
    None for a run from scratch (or a folder that records neither)."""
    run = Path(run)
    status = read_status(run)
    try:
        config = yaml.safe_load((run / "config.yaml").read_text()) or {}
    except (OSError, yaml.YAMLError):
        config = {}
    settings = config.get("settings") if isinstance(config, dict) else None
    for record in (status.get("warm_start"),
                   config.get("warm_start") if isinstance(config, dict) else None,
                   settings.get("warm_start") if isinstance(settings, dict) else None):  # fmt: skip
        if isinstance(record, dict) and record.get("expert"):
            return str(record["expert"])
    return None


def _elapsed_minutes(rows: list[tuple[float, int, float]],
                     elapsed: list[tuple[float, int, float]]) -> np.ndarray | None:  # fmt: skip
    """Minutes of ``time/elapsed_s`` for each (wall time, step, value) row: the elapsed event at
    the row's step nearest in wall time (relay-train logs it right after the evaluation); None
    when some row has none at its step."""
    by_step: dict[int, list[tuple[float, float]]] = {}
    for wall, step, value in elapsed:
        by_step.setdefault(int(step), []).append((wall, value))
    out = []
    for wall, step, _ in rows:
        candidates = by_step.get(int(step))
        if not candidates:
            return None
        out.append(min(candidates, key=lambda c: abs(c[0] - wall))[1] / 60.0)
    return np.array(out, dtype=np.float64)


def read_curves(run: str | os.PathLike, tags: tuple[str, ...] = CURVE_TAGS) -> dict[str, Curve]:
    """The scalars ``tags`` of the run folder ``run`` (all its TensorBoard event files); their
    minutes from ``time/elapsed_s`` where the run logged it (module docstring)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    run = Path(run)
    files = sorted((run / "tb").rglob("events.out.tfevents.*")) if (run / "tb").is_dir() else []
    if not files:
        raise ValueError(f"learning-curve: {str(run)!r} has no TensorBoard events under tb/")
    spg = slots_per_game_step(run)
    raw: dict[str, list[tuple[float, int, float]]] = {t: [] for t in tags}
    elapsed: list[tuple[float, int, float]] = []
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
            if tag == ELAPSED_TAG:
                elapsed += [(e.wall_time, e.step, e.value) for e in events]
    out = {}
    for tag, rows in raw.items():
        if not rows:
            continue
        rows.sort(key=lambda r: (r[1], r[0]))
        arr = np.array(rows, dtype=np.float64)
        minutes = _elapsed_minutes(rows, elapsed) if elapsed else None
        if minutes is None:
            minutes = (arr[:, 0] - t0) / 60.0
        out[tag] = Curve(steps=arr[:, 1] / spg, minutes=minutes, values=arr[:, 2])
    if not out:
        raise ValueError(f"learning-curve: {str(run)!r} logged none of {', '.join(tags)}")
    return out


def plot_learning_curves(
    runs: list[str | os.PathLike], out_stem: str | os.PathLike, labels: list[str] | None = None,
    target: float | None = V_TARGET,
) -> list[Path]:  # fmt: skip
    """Draw the four panels for ``runs`` and write ``out_stem.png`` and ``.pdf``; returns
    both paths. Every panel's legend names each run, each warm-started run's step-0 point
    ("after the warm start (expert: planner)", the run's name first when there are several) and
    the dashed line at ``target`` x the baseline's V on the V panels (none when None)."""
    from relay_gym.evaluation.figures import _save

    return _save(learning_curve_figure(runs, labels, target), out_stem)


def warm_start_label(expert: str, run_name: str | None = None) -> str:
    """The legend entry of a warm-started run's step-0 point."""
    text = f"after the warm start (expert: {expert})"
    return text if run_name is None else f"{run_name}: {text}"


def learning_curve_figure(runs: list[str | os.PathLike], labels: list[str] | None = None,
                          target: float | None = V_TARGET) -> Figure:  # fmt: skip
    """The figure of :func:`plot_learning_curves` (not written)."""
    from relay_gym.evaluation.figures import _new_figure

    if labels is not None and len(labels) != len(runs):
        raise ValueError(f"--labels: got {len(labels)} labels for {len(runs)} runs")
    curves = [read_curves(r) for r in runs]
    experts = [warm_start_expert(r) for r in runs]
    names = labels or [Path(r).name for r in runs]
    fig = _new_figure(10.0, 6.4)
    axes = fig.subplots(2, 2)
    panels = [("eval/V_over_baseline", "V / V_baseline (held-out)", target),
              ("eval/success_rate", "success (held-out)", None)]  # fmt: skip
    for row, (tag, ylabel, hline) in enumerate(panels):
        x_axes = [("steps", "game steps"), ("minutes", "wall-clock minutes since the start")]
        for col, (xname, xlabel) in enumerate(x_axes):
            ax = axes[row][col]
            for name, c, expert in zip(names, curves, experts, strict=True):
                if tag not in c:
                    continue
                xs, ys = getattr(c[tag], xname), c[tag].values
                (line,) = ax.plot(xs, ys, marker=".", label=name)
                first = np.flatnonzero(c[tag].steps == 0)
                if expert is not None and first.size:
                    label = warm_start_label(expert, name if len(runs) > 1 else None)
                    ax.plot(xs[first[-1:]], ys[first[-1:]], linestyle="none", marker="*",
                            markersize=11, color=line.get_color(), markeredgecolor="black",
                            label=label)  # fmt: skip
            if hline is not None:
                ax.axhline(hline, color="grey", linestyle="--", linewidth=0.8,
                           label=f"{hline:g} x the baseline's V")  # fmt: skip
            if tag == "eval/V_over_baseline":
                ax.set_ylim(bottom=max(ax.get_ylim()[0], -0.5))
            if xname == "minutes":  # from the run's start: a warm start's time shows before
                ax.set_xlim(left=0.0)  # its step-0 point
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[1]:
                ax.legend(fontsize=7)
    fig.suptitle("relay-train learning curves (evaluation at C_time = 1.5, paired with the "
                 "baseline)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    return fig
