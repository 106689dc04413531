"""Figures of the corridor trials (thesis figs 4.17-4.19): top views, matplotlib's Agg canvas.

* :func:`plot_corridor_run` -- one run: walls (grey), obstacles (red), the trajectory of P
  (blue) with the robot's footprint (chassis and wheels) every ``footprint_every`` seconds, the
  start, the far-end line, the first contact point if it collided; the push goal as it moved,
  in the world (purple: where the intent pointed, see :func:`forceguide.sim.loop.goal_world`);
  where the planner slowed the push (orange: SharedControl's SHARED_LIMITED, dark red:
  SHARED_BLOCKED, on the trajectory); the sighted person's path if given; below, the speed
  the push asked for (MotionAssistance's twist) and the one sent, with the same marks.
* :func:`plot_corridor_all` -- the 20 layouts in a 4 x 5 grid, each with its obstacles and the
  trajectories of its runs coloured by outcome.
* :func:`plot_corridor_random` -- random corridors, the same way, each its own layout.
* :func:`plot_thesis_figures` -- three runs side by side, as figs. 4.17-4.19.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from .runs import atomic_path
from .top_view import ROBOT_COLOR, RobotShape, draw_obstacles, log_field

__all__ = ["plot_corridor_run", "plot_corridor_all", "plot_corridor_random",
           "plot_thesis_figures", "draw_corridor_run", "layout_of_summary", "OUTCOME_COLORS"]

OUTCOME_COLORS = {"reached_end": "tab:green", "stopped": "tab:orange", "collided": "tab:red"}
GOAL_COLOR = "tab:purple"
LIMITED_COLOR = "tab:orange"
BLOCKED_COLOR = "darkred"
PATH_COLOR = "tab:green"


def _corridor_axes(ax, layout, *, labels: bool = True, x_max: float | None = None) -> None:
    draw_obstacles(ax, layout.obstacles())
    ax.axvline(layout.entrance_x, color="0.6", linestyle=":", linewidth=0.8)
    ax.axvline(layout.end_x, color="0.3", linestyle="--", linewidth=0.8)
    ax.set_aspect("equal")
    ax.set_xlim(-1.1, x_max if x_max is not None else layout.end_x + 0.4)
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


def _shared_bits() -> tuple[int, int]:
    import forceguide as fg

    return int(fg.SHARED_LIMITED), int(fg.SHARED_BLOCKED)


def _goal_world(log: Any) -> np.ndarray:
    from forceguide.sim.loop import goal_world

    pose = log_field(log, "pose")
    return goal_world(pose, log_field(log, "goal"), log_field(log, "goal_odom"),
                      log_field(log, "odom_pose"))


def _every(t: np.ndarray, period: float) -> np.ndarray:
    """Indices of t every ``period`` seconds (and the last one)."""
    if not len(t):
        return np.zeros(0, dtype=int)
    dt = float(t[1] - t[0]) if len(t) > 1 else 1e-3
    idx = np.arange(0, len(t), max(1, int(round(period / dt))))
    if idx[-1] != len(t) - 1:
        idx = np.append(idx, len(t) - 1)
    return idx


def draw_corridor_run(ax, log: Any, *, layout, spec=None, footprint_every: float = 0.5,
                      collision: dict | None = None, path: np.ndarray | None = None,
                      goal_every: float = 0.2, labels: bool = True) -> dict[str, Any]:
    """Draw one run's top view on ``ax`` (see the module docstring); returns what was drawn
    (counts of goal samples and of slowed ticks) for a caption."""
    if spec is None:
        from forceguide.sim.model import platform_spec

        spec = platform_spec()
    shape = RobotShape.from_spec(spec)
    t, pose = log_field(log, "t"), log_field(log, "pose")
    steer = log_field(log, "steer_angle", np.zeros((len(t), 4)))
    goal = _goal_world(log) if len(t) else np.zeros((0, 3))
    gk = _every(t, goal_every)
    gk = gk[np.isfinite(goal[gk, 0])] if len(gk) else gk
    x_max = layout.end_x + 0.4
    if len(gk):  # show the goal while it stays near the corridor
        x_max = max(x_max, min(float(np.nanmax(goal[gk, 0])) + 0.2, layout.end_x + 1.6))
    _corridor_axes(ax, layout, labels=labels, x_max=x_max)
    info: dict[str, Any] = {"goal_samples": int(len(gk)), "limited_ticks": 0, "blocked_ticks": 0}
    if path is not None and len(path):
        path = np.asarray(path)
        ax.plot(path[:, 0], path[:, 1], color=PATH_COLOR, linestyle="--", linewidth=1.0,
                zorder=2, label="the sighted person's path")
    if len(t):
        ks = _every(t, footprint_every)
        for j, k in enumerate(ks):
            last = j == len(ks) - 1
            alpha = 0.9 if last else 0.4
            ax.add_patch(Polygon(shape.chassis(pose[k]), closed=True, fill=False,
                                 edgecolor=ROBOT_COLOR, linewidth=1.4 if last else 0.6,
                                 alpha=alpha, zorder=3))
            for rect in shape.wheels(pose[k], steer[k]):
                ax.add_patch(Polygon(rect, closed=True, facecolor="0.15", edgecolor="none",
                                     alpha=alpha, zorder=3))
        ax.plot(pose[:, 0], pose[:, 1], color=ROBOT_COLOR, linewidth=1.6, zorder=4,
                label="trajectory of P")
        ax.plot(pose[0, 0], pose[0, 1], "o", color=ROBOT_COLOR, markersize=4, zorder=5)
        if len(gk):
            # where the goal was, and (faint) where it pointed from P, every footprint
            ax.plot(goal[gk, 0], goal[gk, 1], ".", color=GOAL_COLOR, markersize=3, zorder=4,
                    label="push goal (world), every %g s; from P every 1 s" % goal_every)
            for k in _every(t, 1.0):
                if np.isfinite(goal[k, 0]):
                    ax.plot([pose[k, 0], goal[k, 0]], [pose[k, 1], goal[k, 1]], color=GOAL_COLOR,
                            linewidth=0.5, alpha=0.35, zorder=3)
        shared = log_field(log, "shared")
        if shared is not None and len(shared) == len(t):
            limited_bit, blocked_bit = _shared_bits()
            shared = shared.astype(np.int64)
            sk = _every(t, 0.05)
            limited = sk[(shared[sk] & limited_bit) != 0]
            blocked = sk[(shared[sk] & blocked_bit) != 0]
            info["limited_ticks"] = int(np.count_nonzero(shared & limited_bit))
            info["blocked_ticks"] = int(np.count_nonzero(shared & blocked_bit))
            if len(limited):
                ax.plot(pose[limited, 0], pose[limited, 1], "o", color=LIMITED_COLOR,
                        markersize=3.5, markerfacecolor="none", zorder=5,
                        label="planner slowed the push (SHARED_LIMITED)")
            if len(blocked):
                ax.plot(pose[blocked, 0], pose[blocked, 1], "s", color=BLOCKED_COLOR,
                        markersize=4, zorder=6, label="planner stopped it (SHARED_BLOCKED)")
    if collision and collision.get("contacts"):
        c = np.array([cc["position"][:2] for cc in collision["contacts"]])
        ax.plot(c[:, 0], c[:, 1], "x", color="k", markersize=9, markeredgewidth=2, zorder=7,
                label="first contact")
    return info


def _speed_strip(ax, log: Any) -> None:
    """The forward speed the push asked for (MotionAssistance) and the one sent, with the
    planner's marks, against time."""
    t = log_field(log, "t")
    user, cmd = log_field(log, "user_twist"), log_field(log, "cmd_twist")
    if t is None or not len(t):
        return
    if user is not None:
        ax.plot(t, user[:, 0], color="0.5", linewidth=1.0, label="asked by the push (user twist)")
    if cmd is not None:
        ax.plot(t, cmd[:, 0], color=ROBOT_COLOR, linewidth=1.2, label="sent (safe twist)")
    shared = log_field(log, "shared")
    if shared is not None and len(shared) == len(t):
        limited_bit, blocked_bit = _shared_bits()
        shared = shared.astype(np.int64)
        top = max(0.1, float(np.nanmax(user[:, 0])) if user is not None else 0.5)
        for bit, color in ((limited_bit, LIMITED_COLOR), (blocked_bit, BLOCKED_COLOR)):
            on = (shared & bit) != 0
            if on.any():
                ax.fill_between(t, 0, top, where=on, color=color, alpha=0.25, linewidth=0,
                                step="post")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("v_x [m/s]")
    ax.grid(True, alpha=0.25)
    ax.legend(fontsize=7, loc="upper right", frameon=False)


def plot_corridor_run(log: Any, png_path: str | Path, *, layout, spec=None, title: str = "",
                      footprint_every: float = 0.5, collision: dict | None = None,
                      path: np.ndarray | None = None, speed: bool = True,
                      dpi: int = 110) -> Path:
    """Top view of one corridor run, like thesis fig. 4.17 (units m), with the push goal and
    the planner's slowing (module docstring), and below it (``speed``) the forward speed over
    time. ``log``: a SimLog or the mapping of timeseries.npz; ``layout``: a CorridorLayout;
    ``spec``: the PlatformSpec (default: the default configuration's); ``path``: (n, 2) a
    sighted person's path."""
    figure = Figure(figsize=(8.6, 6.6 if speed else 5.2), layout="constrained")
    FigureCanvasAgg(figure)
    if speed:
        ax, ax_v = figure.subplots(2, 1, height_ratios=[3.2, 1.0])
    else:
        ax, ax_v = figure.add_subplot(), None
    draw_corridor_run(ax, log, layout=layout, spec=spec, footprint_every=footprint_every,
                      collision=collision, path=path)
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13),
                  ncols=3, frameon=False)
    if ax_v is not None:
        _speed_strip(ax_v, log)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(figure, png_path, dpi)


def layout_of_summary(s: dict[str, Any]):
    """The CorridorLayout a run's summary describes (a thesis layout or any boxes)."""
    from .corridor_layouts import CorridorLayout

    if s.get("source") == "random" or (s.get("positions") == [] and s.get("obstacles")):
        boxes = tuple((tuple(o["center"]), tuple(o["size"])) for o in s["obstacles"])
        return CorridorLayout(int(s["layout"]), (), width=float(s["corridor"]["width"]),
                              length=float(s["corridor"]["length"]),
                              entrance_x=float(s["corridor"]["entrance_x"]), boxes=boxes,
                              source="random")
    return CorridorLayout.of(int(s["layout"]))


def plot_corridor_all(summaries: Sequence[dict], trails: Sequence[np.ndarray], png_path: str | Path,
                      *, dpi: int = 90) -> Path:
    """The 20 layouts (4 x 5 grid, K in reading order), each run's trajectory coloured by its
    outcome (green reached the end, orange stopped, red collided); "[no way]" on layouts the
    lattice search finds no way through for the real footprint."""
    from .corridor_layouts import N_LAYOUTS, CorridorLayout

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
        counts = _draw_trails(ax, runs)
        mark = ""
        if runs:
            s0 = runs[0][0]
            if s0.get("way_exists") is False:
                mark = " [no way]"
            elif s0.get("way_exists") is None and not s0.get("passable", True):
                mark = " [blocked]"
        ax.set_title(f"K={k} {layout.positions}{mark}\n{counts}", fontsize=8)
        ax.tick_params(labelsize=7)
    shared = sorted({s["shared_control"] for s in summaries})
    figure.suptitle(f"corridor, all layouts (shared control: {', '.join(shared)}); "
                    "green reached the end, orange stopped, red collided (x: contact)", fontsize=11)
    return _save(figure, png_path, dpi)


def _draw_trails(ax, runs) -> str:
    outcomes = []
    for s, tr in runs:
        color = OUTCOME_COLORS.get(s["outcome"], "k")
        ax.plot(tr[:, 0], tr[:, 1], color=color, linewidth=1.2)
        contacts = (s.get("collision") or {}).get("contacts") or []
        if contacts:
            ax.plot(contacts[0]["position"][0], contacts[0]["position"][1], "x", color="k",
                    markersize=6, markeredgewidth=1.5)
        outcomes.append(s["outcome"])
    return ", ".join(f"{o.replace('_', ' ')} {outcomes.count(o)}"
                     for o in OUTCOME_COLORS if outcomes.count(o))


def plot_corridor_random(summaries: Sequence[dict], trails: Sequence[np.ndarray],
                         png_path: str | Path, *, max_panels: int = 40, dpi: int = 80) -> Path:
    """Random corridors (the first ``max_panels``), 5 per row, each its own layout and its
    run's trajectory coloured by outcome; the title says whether a way exists."""
    runs = list(zip(summaries, trails))[:max_panels]
    cols = 5
    rows = max(1, (len(runs) + cols - 1) // cols)
    figure = Figure(figsize=(16, 2.6 * rows + 0.6), layout="constrained")
    FigureCanvasAgg(figure)
    axes = np.atleast_1d(figure.subplots(rows, cols, sharex=True, squeeze=False).ravel())
    for ax, (s, tr) in zip(axes, runs):
        layout = layout_of_summary(s)
        _corridor_axes(ax, layout, labels=False)
        ax.set_ylim(-1.75, 1.75)
        counts = _draw_trails(ax, [(s, tr)])
        way = {True: "way", False: "no way", None: "?"}[s.get("way_exists")]
        ax.set_title(f"#{s['layout']}: {len(s['obstacles'])} obst., {layout.width:.2f} m, "
                     f"{way}\n{counts}", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes[len(runs):]:
        ax.set_visible(False)
    figure.suptitle(f"random corridors (first {len(runs)} of {len(summaries)}): green reached "
                    "the end, orange stopped, red collided", fontsize=11)
    return _save(figure, png_path, dpi)


def plot_thesis_figures(runs: Sequence[tuple[Any, Any, dict, str]], png_path: str | Path, *,
                        spec=None, dpi: int = 100) -> Path:
    """Three runs side by side, as figs. 4.17-4.19: ``runs`` of (log, layout, summary,
    caption)."""
    figure = Figure(figsize=(7.0 * len(runs), 5.4), layout="constrained")
    FigureCanvasAgg(figure)
    axes = np.atleast_1d(figure.subplots(1, len(runs)))
    for ax, (log, layout, summary, caption) in zip(axes, runs):
        draw_corridor_run(ax, log, layout=layout, spec=spec, collision=summary.get("collision"),
                          path=_person_path(summary))
        ax.set_title(caption, fontsize=9)
    handles, labels = axes[0].get_legend_handles_labels()
    for ax in axes[1:]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    figure.legend(handles, labels, loc="outside lower center", ncols=4, fontsize=8, frameon=False)
    return _save(figure, png_path, dpi)


def _person_path(summary: dict) -> np.ndarray | None:
    path = (summary.get("pusher") or {}).get("path")
    return None if path is None else np.asarray(path, dtype=float)
