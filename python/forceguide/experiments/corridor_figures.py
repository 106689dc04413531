"""Figures of the corridor trials (thesis figs 4.17-4.19): top views, matplotlib's Agg canvas.

* :func:`plot_corridor_run` -- one run: walls (grey), obstacles (red), the trajectory of P
  (blue) with the robot's footprint (chassis and wheels) every ``footprint_every`` seconds, the
  start, the far-end line, the first contact point if it collided; the outcome in the title.
* :func:`plot_corridor_all` -- the 20 layouts in a 4 x 5 grid, each with its obstacles and the
  trajectories of its runs coloured by outcome.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from .runs import atomic_path
from .video import ROBOT_COLOR, RobotShape, draw_obstacles, log_field

__all__ = ["plot_corridor_run", "plot_corridor_all", "OUTCOME_COLORS"]

OUTCOME_COLORS = {"reached_end": "tab:green", "stopped": "tab:orange", "collided": "tab:red"}


def _corridor_axes(ax, layout, *, labels: bool = True) -> None:
    draw_obstacles(ax, layout.obstacles())
    ax.axvline(layout.entrance_x, color="0.6", linestyle=":", linewidth=0.8)
    ax.axvline(layout.end_x, color="0.3", linestyle="--", linewidth=0.8)
    ax.set_aspect("equal")
    ax.set_xlim(-1.1, layout.end_x + 0.4)
    half = layout.width / 2 + 0.15
    ax.set_ylim(-half, half)
    if labels:
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(True, alpha=0.25)


def _save(figure: Figure, path: Path, dpi: int) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        figure.savefig(tmp, dpi=dpi, format="png")
    return path


def plot_corridor_run(log: Any, png_path: str | Path, *, layout, spec=None, title: str = "",
                      footprint_every: float = 0.5, collision: dict | None = None,
                      dpi: int = 110) -> Path:
    """Top view of one corridor run, like thesis fig. 4.17 (units m). ``log``: a SimLog or
    the mapping of timeseries.npz; ``layout``: a CorridorLayout; ``spec``: the PlatformSpec
    (default: the default configuration's)."""
    if spec is None:
        from forceguide.sim.model import platform_spec

        spec = platform_spec()
    shape = RobotShape.from_spec(spec)
    t, pose = log_field(log, "t"), log_field(log, "pose")
    steer = log_field(log, "steer_angle", np.zeros((len(t), 4)))
    figure = Figure(figsize=(8.0, 5.2), layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    _corridor_axes(ax, layout)
    if len(t):
        dt = float(t[1] - t[0]) if len(t) > 1 else 1e-3
        stride = max(1, int(round(footprint_every / dt)))
        ks = list(range(0, len(t), stride))
        if ks[-1] != len(t) - 1:
            ks.append(len(t) - 1)
        for j, k in enumerate(ks):
            last = j == len(ks) - 1
            alpha = 0.9 if last else 0.45
            ax.add_patch(Polygon(shape.chassis(pose[k]), closed=True, fill=False,
                                 edgecolor=ROBOT_COLOR, linewidth=1.4 if last else 0.7,
                                 alpha=alpha, zorder=3))
            for rect in shape.wheels(pose[k], steer[k]):
                ax.add_patch(Polygon(rect, closed=True, facecolor="0.15", edgecolor="none",
                                     alpha=alpha, zorder=3))
        ax.plot(pose[:, 0], pose[:, 1], color=ROBOT_COLOR, linewidth=1.6, zorder=4,
                label="trajectory of P")
        ax.plot(pose[0, 0], pose[0, 1], "o", color=ROBOT_COLOR, markersize=4, zorder=5)
    if collision and collision.get("contacts"):
        c = np.array([cc["position"][:2] for cc in collision["contacts"]])
        ax.plot(c[:, 0], c[:, 1], "x", color="k", markersize=9, markeredgewidth=2, zorder=6,
                label="first contact")
    figure.legend(loc="outside lower center", ncols=2, fontsize=8, frameon=False)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(figure, png_path, dpi)


def plot_corridor_all(summaries: Sequence[dict], trails: Sequence[np.ndarray], png_path: str | Path,
                      *, dpi: int = 90) -> Path:
    """The 20 layouts (4 x 5 grid, K in reading order), each run's trajectory coloured by its
    outcome (green reached the end, orange stopped, red collided)."""
    from .corridor import N_LAYOUTS, CorridorLayout

    figure = Figure(figsize=(16, 10), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(4, 5, sharex=True, sharey=True).ravel()
    by_layout: dict[int, list[tuple[dict, np.ndarray]]] = {}
    for s, tr in zip(summaries, trails):
        by_layout.setdefault(int(s["layout"]), []).append((s, tr))
    for k in range(N_LAYOUTS):
        ax = axes[k]
        layout = CorridorLayout.of(k)
        _corridor_axes(ax, layout, labels=False)
        runs = by_layout.get(k, [])
        outcomes = []
        for s, tr in runs:
            color = OUTCOME_COLORS.get(s["outcome"], "k")
            ax.plot(tr[:, 0], tr[:, 1], color=color, linewidth=1.2)
            contacts = (s.get("collision") or {}).get("contacts") or []
            if contacts:
                ax.plot(contacts[0]["position"][0], contacts[0]["position"][1], "x", color="k",
                        markersize=6, markeredgewidth=1.5)
            outcomes.append(s["outcome"])
        counts = ", ".join(f"{o.replace('_', ' ')} {outcomes.count(o)}"
                           for o in OUTCOME_COLORS if outcomes.count(o))
        mark = " [blocked]" if runs and not runs[0][0].get("passable", True) else ""
        ax.set_title(f"K={k} {layout.positions}{mark}\n{counts}", fontsize=8)
        ax.tick_params(labelsize=7)
    shared = sorted({s["shared_control"] for s in summaries})
    figure.suptitle(f"corridor, all layouts (shared control: {', '.join(shared)}); "
                    "green reached the end, orange stopped, red collided (x: contact)", fontsize=11)
    return _save(figure, png_path, dpi)
