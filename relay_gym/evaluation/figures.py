"""The harness's figures (matplotlib's Agg canvas, no pyplot): PNG and PDF, the animation a GIF.

* :func:`plot_paired`: policy versus baseline, one figure per metric (V, T_del, D_tot), one panel
  per (scenario, K): a scatter of the policy's figure (y) against the baseline's (x) on the same
  state, with the diagonal y = x (a scatter keeps the pairing that box plots would lose); each
  panel prints the share of states where the policy is better (higher V, lower T_del, lower
  D_tot; ties not counted) and the mean difference. Failed episodes sit at T_del = T_max.
* :func:`plot_trajectories`: rollouts of chosen states (columns) by chosen policies (rows), drawn
  with :func:`relay_gym.envs.render.draw_scene` (bases and ranges, jammer area and path, drone
  paths, stars where a drone picked the message up).
* :func:`plot_value_histograms`: the distribution of V for several K (the paper: baseline,
  K = 2, 10, 20), as densities of V and of the standardised V (V - mean) / std.
* :func:`plot_budget`: budget(R; K) against R in [K, K + 4] R_com for several K, from the
  paper's table (K <= 20) and, where it can be made, the budget derived from the baseline.
* :func:`animate_episode`: an animated GIF of one episode (matplotlib's PillowWriter).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from relay_gym.baseline.derived_budget import resolve_budget
from relay_gym.core.budget import budget_values
from relay_gym.core.config import SCENARIOS, RelayConfig
from relay_gym.core.engine import RelayEngine
from relay_gym.core.initial_states import InitialStates
from relay_gym.core.policy import BatchPolicy
from relay_gym.core.rollout import play
from relay_gym.envs.render import HOLDER_COLOUR, EpisodeTrace, draw_scene

#: Metric -> (axis label, True if higher is better).
METRICS = {
    "V": ("V (value)", True),
    "T_del": ("T_del [steps]", False),
    "D_tot": ("D_tot [R_com]", False),
}
FORMATS = ("png", "pdf")
DELIVERED_COLOUR = "tab:blue"
FAILED_COLOUR = "tab:red"


def _new_figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, out_stem: str | os.PathLike) -> list[Path]:
    """Write ``out_stem.png`` and ``out_stem.pdf``; return both paths."""
    stem = Path(out_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in FORMATS:
        path = stem.with_name(f"{stem.name}.{fmt}")
        fig.savefig(path)
        paths.append(path)
    return paths


# ---------------------------------------------------------------------- paired comparison
def plot_paired(
    results: dict[str, np.ndarray],
    out_stem: str | os.PathLike,
    policy: str,
    baseline: str = "baseline",
    metrics: Sequence[str] = ("V", "T_del", "D_tot"),
    scenarios: Sequence[str] | None = None,
    agents: Sequence[int] | None = None,
) -> list[Path]:
    """Paired comparison of ``policy`` with ``baseline`` from per-state results (columns as
    ``relay_gym.evaluation.results.read_results`` returns them): one figure per metric, written
    to ``{out_stem}_{metric}.png`` and ``.pdf``; panels (scenario rows, K columns) over the
    states both were played on. Returns the paths written."""
    for m in metrics:
        if m not in METRICS:
            raise ValueError(f"metrics: got {m!r}; allowed: {', '.join(METRICS)}")
    from relay_gym.evaluation.results import check_labels

    check_labels(results, [policy, baseline], "plot_paired")
    pol, base = results["policy"] == policy, results["policy"] == baseline
    present = set(results["scenario"][pol].tolist())
    scen = [s for s in (scenarios or SCENARIOS) if s in present]
    ks = sorted(set(results["K"][pol].tolist())) if agents is None else list(agents)
    if not scen or not ks:
        raise ValueError("plot_paired: no (scenario, K) with results of the policy")
    pairs = {}
    for s in scen:
        for k in ks:
            pairs[s, k] = _pair(results, pol, base, s, k)
    paths = []
    for m in metrics:
        label, higher_better = METRICS[m]
        fig = _new_figure(max(3.1 * len(ks) + 0.6, 6.0), 3.35 * len(scen) + 1.0)
        axes = fig.subplots(len(scen), len(ks), squeeze=False)
        for i, s in enumerate(scen):
            for j, k in enumerate(ks):
                _paired_panel(axes[i, j], pairs[s, k], m, higher_better, policy, f"{s}, K={k}")
                if i == len(scen) - 1:
                    axes[i, j].set_xlabel(f"{baseline}: {label}", fontsize=8)
                if j == 0:
                    axes[i, j].set_ylabel(f"{policy}: {label}", fontsize=8)
        fig.suptitle(f"{policy} versus {baseline}, {m} per state (dashed: equal)", fontsize=11)
        fig.legend(
            handles=[
                Line2D([], [], marker="o", ls="", color=DELIVERED_COLOUR,
                       label=f"{policy} delivered"),
                Line2D([], [], marker="x", ls="", color=FAILED_COLOUR,
                       label=f"{policy} failed (T_del = T_max)"),
            ],
            loc="lower center", ncol=2, fontsize=8, frameon=False,
        )  # fmt: skip
        fig.tight_layout(rect=(0, 0.04, 1, 1))
        paths += _save(fig, f"{out_stem}_{m}")
    return paths


def _pair(results, pol, base, scenario, K) -> dict[str, np.ndarray]:
    """The metrics of policy and baseline on the states both were played on, by idx."""
    sel = (results["scenario"] == scenario) & (results["K"] == K)
    p_idx, b_idx = results["idx"][pol & sel], results["idx"][base & sel]
    common, pi, bi = np.intersect1d(p_idx, b_idx, return_indices=True)
    p_rows, b_rows = np.flatnonzero(pol & sel)[pi], np.flatnonzero(base & sel)[bi]
    out = {"n": np.array(common.shape[0]), "success": results["success"][p_rows]}
    for m in METRICS:
        out[m] = results[m][p_rows].astype(np.float64)
        out[f"{m}_base"] = results[m][b_rows].astype(np.float64)
    return out


def _paired_panel(ax, pair, metric, higher_better, policy, title) -> None:
    y, x = pair[metric], pair[f"{metric}_base"]
    ax.tick_params(labelsize=7)
    ax.xaxis.set_major_locator(MaxNLocator(5))
    ax.yaxis.set_major_locator(MaxNLocator(5))
    if x.shape[0] == 0:
        ax.set_title(f"{title}\nno paired states", fontsize=8)
        return
    both = np.concatenate([x, y])
    lo, hi = np.quantile(both, 0.005), both.max()
    if metric != "V":  # T_del and D_tot are >= 0: start the axes at 0
        lo = 0.0
    pad = 0.04 * (hi - lo if hi > lo else 1.0)
    lo, hi = lo - pad, hi + pad
    ok = pair["success"] > 0
    ax.scatter(x[ok], y[ok], s=4, alpha=0.4, lw=0, color=DELIVERED_COLOUR, rasterized=True)
    ax.scatter(x[~ok], y[~ok], s=7, alpha=0.5, lw=0.6, marker="x", color=FAILED_COLOUR,
               rasterized=True)  # fmt: skip
    ax.plot([lo, hi], [lo, hi], color="black", lw=0.8, ls="--")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal", adjustable="box")
    better = y > x if higher_better else y < x
    text = f"n={x.shape[0]}: better in {100 * better.mean():.0f}%, mean diff {np.mean(y - x):+.3g}"
    outside = int(np.sum((x < lo) | (y < lo)))
    if outside:
        text += f"; {outside} below axes"
    ax.set_title(f"{title}\n{text}", fontsize=7.5)


# ---------------------------------------------------------------------- trajectories
@dataclass
class Recording:
    """A batched episode recorded step by step: positions (T + 1, n, K, 2), holders
    (T + 1, n, K), phi (T + 1, n, K), jammer (T + 1, n, 2), end (n,) steps played, delivered
    (n,) and the config."""

    config: RelayConfig
    R: np.ndarray
    positions: np.ndarray
    holders: np.ndarray
    phi: np.ndarray
    jammer: np.ndarray
    end: np.ndarray
    delivered: np.ndarray
    metrics: dict[str, np.ndarray] = field(default_factory=dict)
    """The engine's per-episode metrics of every game (success, T_del, D_tot, V, budget)."""

    def trace(self, g: int, t: int | None = None) -> EpisodeTrace:
        """Game ``g`` up to step ``t`` (default: its end) as a :class:`EpisodeTrace`."""
        end = int(self.end[g])
        t = end if t is None else min(int(t), end)
        return EpisodeTrace(
            R=float(self.R[g]),
            positions=self.positions[: t + 1, g],
            holders=self.holders[: t + 1, g],
            phi=self.phi[t, g],
            jammer=self.jammer[: t + 1, g] if self.config.jammer else None,
            t=t,
            delivered=bool(self.delivered[g]) and t == end,
        )


def record_episodes(policy: BatchPolicy, config: RelayConfig, states: InitialStates) -> Recording:
    """Play ``policy`` from ``states`` (one batched engine), recording every step."""
    engine = RelayEngine(config, len(states))
    engine.reset(states)
    frames: list[tuple[np.ndarray, ...]] = []

    def record(e: RelayEngine) -> None:
        frames.append((e.pos.copy(), e.holds.copy(), e.phi.copy(), e.jam_pos.copy()))

    play(policy, engine, observe=record)
    pos, holds, phi, jam = (np.stack(a) for a in zip(*frames, strict=True))
    return Recording(config, engine.R.copy(), pos, holds, phi, jam, engine.t.copy(),
                     engine.w >= 1, engine.episode_metrics())  # fmt: skip


def _scene_legend(fig: Figure, config: RelayConfig) -> None:
    handles = [
        Line2D([], [], marker="s", ls="", color="black", label="bases s, r (dashed: range R_com)"),
        Line2D([], [], marker="o", ls="", color=HOLDER_COLOUR, mec="black", label="holds message"),
        Line2D([], [], marker="o", ls="", color="tab:blue", mec="black", label="no message"),
        Line2D([], [], marker="*", ls="", color=HOLDER_COLOUR, mec="black", ms=10,
               label="picked the message up"),
        Line2D([], [], color="0.4", label="drone path"),
    ]  # fmt: skip
    if config.jammer:
        handles += [
            Line2D([], [], marker="X", ls=":", color="tab:red", label="jammer and its path"),
            Line2D([], [], color="tab:red", alpha=0.3, lw=6, label="jammer area C"),
        ]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 4), fontsize=8,
               frameon=False)  # fmt: skip


def plot_trajectories(
    config: RelayConfig,
    states: InitialStates,
    policies: dict[str, BatchPolicy],
    out_stem: str | os.PathLike,
    state_labels: Sequence[str] | None = None,
) -> list[Path]:
    """Rollouts of every state of ``states`` (columns) by each policy of ``policies`` (rows,
    name -> policy), side by side; writes ``out_stem.png`` and ``.pdf``."""
    if not policies:
        raise ValueError("plot_trajectories: policies is empty")
    n = len(states)
    labels = list(state_labels) if state_labels is not None else [f"state {i}" for i in range(n)]
    if len(labels) != n:
        raise ValueError(f"state_labels: got {len(labels)} labels for {n} states")
    fig = _new_figure(5.2 * n, 3.3 * len(policies) + 0.8)
    axes = fig.subplots(len(policies), n, squeeze=False)
    for i, (name, policy) in enumerate(policies.items()):
        rec = record_episodes(policy, config, states)
        for g in range(n):
            ax = axes[i, g]
            draw_scene(ax, config, rec.trace(g), title=f"{name}, {labels[g]}")
            ax.get_legend().remove()
            ax.title.set_fontsize(9)
            ax.tick_params(labelsize=7)
            ax.xaxis.label.set_fontsize(8)
            ax.yaxis.label.set_fontsize(8)
    for g in range(n):  # the same axes for one state in every row, for comparison
        xs = np.array([axes[i, g].get_xlim() for i in range(len(policies))])
        ys = np.array([axes[i, g].get_ylim() for i in range(len(policies))])
        for i in range(len(policies)):
            axes[i, g].set_xlim(xs[:, 0].min(), xs[:, 1].max())
            axes[i, g].set_ylim(ys[:, 0].min(), ys[:, 1].max())
    _scene_legend(fig, config)
    fig.suptitle(f"Rollout trajectories, {config.scenario}, K={config.n_agents}", fontsize=11)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return _save(fig, out_stem)


# ---------------------------------------------------------------------- value histograms
def plot_value_histograms(
    values: dict[int, np.ndarray],
    out_stem: str | os.PathLike,
    label: str = "baseline, iso",
    bins: int = 50,
) -> list[Path]:
    """Histograms of V for several K (``values``: K -> V per state), as densities of V and of
    the standardised V; writes ``out_stem.png`` and ``.pdf``."""
    if not values:
        raise ValueError("plot_value_histograms: values is empty")
    fig = _new_figure(10.5, 4.0)
    ax_v, ax_z = fig.subplots(1, 2)
    colours = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, len(values)))
    for colour, (K, v) in zip(colours, sorted(values.items()), strict=True):
        v = np.asarray(v, dtype=np.float64)
        std = v.std()
        name = f"K={K} (n={v.shape[0]}, mean {v.mean():.2f})"
        ax_v.hist(v, bins=bins, density=True, histtype="step", lw=1.4, color=colour, label=name)
        z = (v - v.mean()) / (std if std > 0 else 1.0)
        ax_z.hist(z, bins=bins, density=True, histtype="step", lw=1.4, color=colour,
                  label=f"K={K}")  # fmt: skip
    ax_v.set_xlabel("V")
    ax_v.set_ylabel("density")
    ax_v.set_title(f"Values, {label}", fontsize=10)
    ax_v.legend(fontsize=8)
    ax_z.set_xlabel("(V - mean V) / std V")
    ax_z.set_ylabel("density")
    ax_z.set_title("Standardised values: the shape across K", fontsize=10)
    ax_z.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, out_stem)


# ---------------------------------------------------------------------- budget
def plot_budget(
    agents: Sequence[int],
    out_stem: str | os.PathLike,
    sources: Sequence[str] = ("table", "derived"),
    config: RelayConfig | None = None,
    n_points: int = 81,
    log_y: bool = True,
) -> list[Path]:
    """budget(R; K) against R in [K, K + 4] R_com for each K of ``agents``, one line per
    (K, source); solid: the paper's table, dashed: derived from the baseline. A source that
    cannot be made for a K (the table beyond K = 20, a derived budget that fails) is skipped
    and noted in the legend. ``config`` gives the other game parameters (default: defaults);
    ``log_y`` draws the budget on a log scale (K = 1 and K = 20 differ a hundredfold)."""
    base = config or RelayConfig()
    fig = _new_figure(7.5, 4.8)
    ax = fig.add_subplot()
    colours = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, len(agents)))
    styles = {"table": "-", "derived": "--"}
    skipped = []
    for colour, K in zip(colours, agents, strict=True):
        R = np.linspace(K, K + 4, n_points) * base.r_com
        for source in sources:
            if source not in styles:
                raise ValueError(f"sources: got {source!r}; allowed: 'table' or 'derived'")
            try:
                cfg = dataclasses.replace(base, n_agents=K, budget=source, budget_coefficients=None)
                b = budget_values(resolve_budget(cfg), R)
            except (ValueError, RuntimeError):
                skipped.append(f"{source} K={K}")
                continue
            ax.plot(R, b, color=colour, ls=styles[source], lw=1.5,
                    label=f"K={K}, {source}")  # fmt: skip
    ax.set_xlabel("R [R_com]")
    ax.set_ylabel("budget(R; K)" + (" (log scale)" if log_y else ""))
    if log_y:
        ax.set_yscale("log")
    ax.set_title("Budget against the base distance R (R in [K, K + 4] R_com)", fontsize=10)
    ax.grid(alpha=0.3)
    if skipped:
        ax.plot([], [], ls="", label="not available: " + ", ".join(skipped))
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return _save(fig, out_stem)


# ---------------------------------------------------------------------- animation
def animate_episode(
    config: RelayConfig,
    state: InitialStates,
    policy: BatchPolicy,
    out_path: str | os.PathLike,
    fps: int = 8,
    title: str | None = None,
    dpi: int = 90,
) -> Path:
    """An animated GIF of the episode of ``policy`` from the single state ``state`` (one frame
    per step, then the last frame held for a second); returns the path."""
    from matplotlib.animation import PillowWriter

    if len(state) != 1:
        raise ValueError(f"animate_episode: got {len(state)} states; expected 1")
    rec = record_episodes(policy, config, state)
    path = Path(out_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = _new_figure(7.5, 4.2)
    ax = fig.add_subplot()
    # fixed axes over the whole episode, so the frames do not jump
    full = rec.trace(0)
    pts = np.concatenate([full.positions.reshape(-1, 2), [[0.0, 0.0], [full.R, 0.0]]])
    lo, hi = pts.min(axis=0) - 1.7 * config.r_com, pts.max(axis=0) + 1.7 * config.r_com
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(path), dpi):
        end = int(rec.end[0])
        for t in list(range(end + 1)) + [end] * fps:
            ax.clear()
            draw_scene(ax, config, rec.trace(0, t), title=title)
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[1], hi[1])
            fig.tight_layout()
            writer.grab_frame()
    return path
