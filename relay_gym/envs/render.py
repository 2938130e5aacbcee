"""Pictures of the relay game with matplotlib (Agg): one frame, or a whole episode.

The one renderer of every view: :class:`relay_gym.envs.env.RelayEnv`, the PettingZoo
``parallel_env`` and the SB3 VecEnvs (``render_mode="rgb_array"``) all draw their frames with
:class:`SceneRenderer`; the batched views keep their games' trails with :class:`TraceRecorder`.

A frame shows the sender base s and receiver base r with their communication range R_com, the
jammer area C (red capsule) with the jammer and its path, each drone's trail, its position
(filled orange while it holds the message), its antenna boresight and boresight range in
directional scenarios, and the step counter.
"""

from __future__ import annotations

from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyBboxPatch, Wedge

from relay_gym.core.config import RelayConfig
from relay_gym.core.initial_states import JAMMER_AREA_RADIUS

HOLDER_COLOUR = "tab:orange"
DRONE_COLOUR = "tab:blue"
JAMMER_COLOUR = "tab:red"


@dataclass
class EpisodeTrace:
    """What a picture of one game needs (lengths in R_com, angles in radians).

    ``positions`` (T + 1, K, 2) and ``holders`` (T + 1, K) over time, ``phi`` (K,) now,
    ``jammer`` (T + 1, 2) or None, ``t`` steps played, ``delivered``.
    """

    R: float
    positions: np.ndarray
    holders: np.ndarray
    phi: np.ndarray
    jammer: np.ndarray | None
    t: int
    delivered: bool


def draw_scene(
    ax: Axes,
    config: RelayConfig,
    trace: EpisodeTrace,
    title: str | None = None,
    highlight: int | None = None,
) -> None:
    """Draw one game's bases, jammer, drone trails and drones on ``ax``; ``highlight`` rings
    one drone (an SB3 slot's own drone)."""
    R, rc = trace.R, config.r_com
    if config.jammer:
        w = JAMMER_AREA_RADIUS * rc
        ax.add_patch(
            FancyBboxPatch(
                (0.0, -w), R, 2 * w, boxstyle=f"round,pad=0,rounding_size={w}",
                mutation_aspect=1.0, facecolor=JAMMER_COLOUR, alpha=0.08,
                edgecolor=JAMMER_COLOUR, lw=0.8, label="jammer area C",
            )
        )  # fmt: skip
    for x, name in ((0.0, "s"), (R, "r")):
        ax.add_patch(Circle((x, 0.0), rc, facecolor="0.85", alpha=0.5, edgecolor="0.5", ls="--"))
        ax.plot([x], [0.0], marker="s", ms=9, color="black", zorder=5)
        ax.annotate(name, (x, 0.0), xytext=(0, -14), textcoords="offset points", ha="center")
    if trace.delivered:
        ax.add_patch(Circle((R, 0.0), 0.25 * rc, color="tab:green", alpha=0.6, zorder=4))
    if config.jammer and trace.jammer is not None:
        ax.plot(trace.jammer[:, 0], trace.jammer[:, 1], color=JAMMER_COLOUR, lw=0.8, ls=":")
        ax.plot(*trace.jammer[-1], marker="X", ms=11, color=JAMMER_COLOUR, zorder=6, label="jammer")
    K = trace.positions.shape[1]
    holders_now = trace.holders[-1]
    for k in range(K):
        path = trace.positions[:, k]
        ax.plot(path[:, 0], path[:, 1], color="0.4", lw=0.9, alpha=0.8)
        got = np.flatnonzero(trace.holders[:, k])
        if got.size and got[0] > 0:  # where the drone picked the message up
            ax.plot(*path[got[0]], marker="*", ms=9, color=HOLDER_COLOUR, mec="black", mew=0.4)
        x, y = path[-1]
        colour = HOLDER_COLOUR if holders_now[k] else DRONE_COLOUR
        ax.plot([x], [y], marker="o", ms=8, color=colour, mec="black", zorder=7)
        ax.annotate(str(k), (x, y), xytext=(5, 4), textcoords="offset points", fontsize=8)
        if highlight == k:
            ax.add_patch(Circle((x, y), 0.22 * rc, fill=False, edgecolor="black", lw=1.6, zorder=8))
        if config.directional:
            deg = np.degrees(trace.phi[k])
            ax.add_patch(
                Wedge((x, y), np.sqrt(config.n_elements) * rc, deg - 20, deg + 20,
                      color=colour, alpha=0.15, lw=0)
            )  # fmt: skip
            ax.arrow(x, y, 0.45 * np.cos(trace.phi[k]), 0.45 * np.sin(trace.phi[k]),
                     head_width=0.1, color="black", lw=0.8, zorder=8)  # fmt: skip
    ax.plot([], [], marker="o", ls="", color=HOLDER_COLOUR, mec="black", label="holds message")
    ax.plot([], [], marker="o", ls="", color=DRONE_COLOUR, mec="black", label="no message")
    pts = np.concatenate([trace.positions.reshape(-1, 2), [[0.0, 0.0], [R, 0.0]]])
    lo = pts.min(axis=0) - 1.7 * rc
    hi = pts.max(axis=0) + 1.7 * rc
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [R_com]")
    ax.set_ylabel("y [R_com]")
    status = "delivered" if trace.delivered else "in flight"
    head = title or f"{config.scenario}, K={K}"
    if highlight is not None:
        head += f", drone {highlight}"
    ax.set_title(f"{head}: R={R:.2f}, t={trace.t}, {status}", fontsize=10)
    ax.legend(loc="best", fontsize=7, framealpha=0.8)


def figure_to_rgb(fig: Figure) -> np.ndarray:
    """The figure as an (H, W, 3) uint8 array."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


class SceneRenderer:
    """Keeps one figure and draws frames of a game into it (for ``render()``)."""

    def __init__(self, config: RelayConfig, human: bool = False) -> None:
        self.config = config
        self.human = human
        if human:  # a window through pyplot (falls back to drawing only on a headless machine)
            import matplotlib.pyplot as plt

            plt.ion()
            self.fig = plt.figure(figsize=(8, 4.5), dpi=80)
        else:  # off-screen: no pyplot, no window
            self.fig = Figure(figsize=(8, 4.5), dpi=80)
            FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_subplot()
        # a fixed layout: tight_layout at every frame would cost about half of the frame's time
        self.fig.subplots_adjust(left=0.09, right=0.98, bottom=0.11, top=0.93)

    def draw(self, trace: EpisodeTrace, highlight: int | None = None) -> np.ndarray | None:
        """Draw ``trace``; return the RGB frame (rgb_array) or show it (human)."""
        self.ax.clear()
        draw_scene(self.ax, self.config, trace, highlight=highlight)
        if self.human:
            self.fig.canvas.draw_idle()
            if matplotlib.get_backend().lower() != "agg":
                import matplotlib.pyplot as plt

                plt.pause(0.001)
            return None
        return figure_to_rgb(self.fig)

    def close(self) -> None:
        if self.human:
            import matplotlib.pyplot as plt

            plt.close(self.fig)


#: The render modes of the views that draw with :class:`SceneRenderer`.
RENDER_MODES = ("human", "rgb_array")
#: Frames per second of an episode's video (the views' ``metadata["render_fps"]``).
RENDER_FPS = 8


def check_render_mode(render_mode: str | None, allowed: tuple[str, ...], name: str) -> str | None:
    """``render_mode`` if it is None or one of ``allowed``; else ``ValueError`` naming both."""
    if render_mode is not None and render_mode not in allowed:
        raise ValueError(f"{name}: render_mode: got {render_mode!r}; allowed: None, "
                         f"{', '.join(repr(m) for m in allowed)}")  # fmt: skip
    return render_mode


class TraceRecorder:
    """The trails of every game of a batched engine since its last reset, for pictures.

    ``restart(games)`` after those games were reset, ``record()`` after every step; ``trace(g)``
    is game g's episode so far as an :class:`EpisodeTrace`.
    """

    def __init__(self, engine) -> None:  # noqa: ANN001 - a RelayEngine
        self.engine = engine
        n = engine.n_envs
        self._pos: list[list[np.ndarray]] = [[] for _ in range(n)]
        self._holds: list[list[np.ndarray]] = [[] for _ in range(n)]
        self._jam: list[list[np.ndarray]] = [[] for _ in range(n)]

    def restart(self, games: np.ndarray | list[int] | None = None) -> None:
        """Start new trails for ``games`` (all if None) at the engine's current state."""
        e = self.engine
        for g in range(e.n_envs) if games is None else [int(i) for i in games]:
            self._pos[g] = [e.pos[g].copy()]
            self._holds[g] = [e.holds[g].copy()]
            self._jam[g] = [e.jam_pos[g].copy()]

    def record(self) -> None:
        """Append the engine's current state to every game's trail."""
        e = self.engine
        for g in range(e.n_envs):
            self._pos[g].append(e.pos[g].copy())
            self._holds[g].append(e.holds[g].copy())
            self._jam[g].append(e.jam_pos[g].copy())

    def trace(self, g: int) -> EpisodeTrace:
        """Game ``g``'s episode so far."""
        e = self.engine
        pos = self._pos[g] or [e.pos[g].copy()]
        return EpisodeTrace(
            R=float(e.R[g]),
            positions=np.stack(pos),
            holders=np.stack(self._holds[g] or [e.holds[g].copy()]),
            phi=e.phi[g].copy(),
            jammer=np.stack(self._jam[g]) if e.config.jammer and self._jam[g] else None,
            t=int(e.t[g]),
            delivered=bool(e.w[g] >= 1),
        )
