"""Figures of the push test and the path-following trial, after the thesis's figs. 4.12-4.15.

* :func:`plot_wrench_tracking` -- fig. 4.13: the estimated F'_APP, T'_APP (solid) against the
  applied F_APP, T_APP (dotted) over time, one column per run;
* :func:`plot_wrench_velocity` -- fig. 4.14: F'_APP with V_x and T'_APP with V_theta (twin axes);
* :func:`plot_trajectories` -- fig. 4.12: the path of P over the reference path;
* :func:`plot_velocity_comparison` -- fig. 4.15: V_x and V_theta of several runs.

Matplotlib's object API on the Agg canvas (no pyplot, no global state), written atomically.
Units: N, N m, m/s, rad/s, m; the robot frame's x forward (the thesis's F'_APPy), z up.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .runs import atomic_path

__all__ = ["Series", "plot_wrench_tracking", "plot_wrench_velocity", "plot_trajectories",
           "plot_velocity_comparison", "MODE_COLORS"]

#: background tint of each controller mode (1 forward, 2 lateral, 3 rotation)
MODE_COLORS = {1: "#e8f1fb", 2: "#fbf3e0", 3: "#eeeeee"}
_LABELS = {"fx": ("F'_APP x / F_APP x", "force x [N]"), "fy": ("F'_APP y / F_APP y", "force y [N]"),
           "tz": ("T'_APP / T_APP", "torque z [N m]")}
_INDEX = {"fx": 0, "fy": 1, "tz": 2}


@dataclass
class Series:
    """One run's signals for a figure (arrays over the same time base)."""

    label: str
    t: np.ndarray
    wrench_est: np.ndarray | None = None    #: (N, 3) fx, fy, tz estimated
    wrench_true: np.ndarray | None = None   #: (N, 3) applied
    twist: np.ndarray | None = None         #: (N, 3) vx, vy, wz
    pose: np.ndarray | None = None          #: (N, 3) x, y, yaw
    mode: np.ndarray | None = None          #: (N,) 1, 2, 3
    color: str = "tab:blue"

    @classmethod
    def from_log(cls, log: Any, label: str, color: str = "tab:blue") -> "Series":
        return cls(label, log.t, log.wrench_est, log.wrench_true, log.twist, log.pose, log.mode, color)


def _figure(rows: int, cols: int, width: float, height: float, sharex: bool = True):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    return fig, axes


def _save(fig, path: str | Path, dpi: int = 110) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return path


def _decimate(n: int, max_points: int = 6000) -> slice:
    return slice(None, None, max(1, n // max_points))


def _shade_modes(ax, t: np.ndarray, mode: np.ndarray | None) -> None:
    """Tint the background by the controller's mode (contiguous stretches)."""
    if mode is None or len(t) == 0:
        return
    change = np.flatnonzero(np.diff(mode)) + 1
    starts = np.concatenate([[0], change])
    stops = np.concatenate([change, [len(t) - 1]])
    for a, b in zip(starts, stops):
        color = MODE_COLORS.get(int(mode[a]))
        if color:
            ax.axvspan(t[a], t[b], color=color, lw=0, zorder=0)


def _window(ax, window: Sequence[float] | None) -> None:
    if window is not None:
        for x in window:
            ax.axvline(x, color="0.35", lw=0.8, ls="--", zorder=1)


def plot_wrench_tracking(path: str | Path, runs: Sequence[Series], *,
                         components: Sequence[str] = ("fx", "tz"), title: str = "",
                         window: Sequence[float] | None = None, shade_modes: bool = True) -> Path:
    """Fig. 4.13: per run (column) and component (row), the estimate (solid) and the applied
    wrench (dotted) over time. ``window`` (t0, t1): dashed lines at the evaluation window."""
    fig, axes = _figure(len(components), len(runs), 5.5 * len(runs) + 1.0, 2.3 * len(components) + 0.8)
    for j, run in enumerate(runs):
        sl = _decimate(len(run.t))
        t = run.t[sl]
        for i, comp in enumerate(components):
            ax = axes[i][j]
            k = _INDEX[comp]
            if shade_modes:
                _shade_modes(ax, t, None if run.mode is None else run.mode[sl])
            _window(ax, window)
            ax.plot(t, run.wrench_est[sl, k], color=run.color, lw=1.0, label="estimate (solid)")
            ax.plot(t, run.wrench_true[sl, k], color="k", lw=1.2, ls=":", label="applied (dotted)")
            ax.set_ylabel(_LABELS[comp][1])
            ax.grid(alpha=0.3)
            if i == 0:
                ax.set_title(f"{run.label}: {_LABELS[comp][0]}" if run.label else _LABELS[comp][0],
                             fontsize=10)
                ax.legend(loc="upper right", fontsize=8)
            else:
                ax.set_title(_LABELS[comp][0], fontsize=10)
        axes[-1][j].set_xlabel("time [s]")
    if title:
        fig.suptitle(title, fontsize=11)
    return _save(fig, path)


def plot_wrench_velocity(path: str | Path, runs: Sequence[Series], *, title: str = "",
                         shade_modes: bool = False) -> Path:
    """Fig. 4.14: per run (column), F'_APP x (blue) with V_x (green) and T'_APP (blue) with
    V_theta (green) over time, each pair on twin axes."""
    fig, axes = _figure(2, len(runs), 5.5 * len(runs) + 1.0, 5.2)
    pairs = ((0, 0, "F'_APP x [N]", "V_x [m/s]"), (2, 2, "T'_APP [N m]", "V_theta [rad/s]"))
    for j, run in enumerate(runs):
        sl = _decimate(len(run.t))
        t = run.t[sl]
        for i, (kw, kv, lw_label, lv_label) in enumerate(pairs):
            ax = axes[i][j]
            if shade_modes:
                _shade_modes(ax, t, None if run.mode is None else run.mode[sl])
            ax.plot(t, run.wrench_est[sl, kw], color="tab:blue", lw=1.0)
            ax.set_ylabel(lw_label, color="tab:blue")
            ax.tick_params(axis="y", labelcolor="tab:blue")
            ax.grid(alpha=0.3)
            twin = ax.twinx()
            twin.plot(t, run.twist[sl, kv], color="tab:green", lw=1.4)
            twin.set_ylabel(lv_label, color="tab:green")
            twin.tick_params(axis="y", labelcolor="tab:green")
            _align_zero(ax, twin)
            if i == 0:
                ax.set_title(f"{run.label}: F'_APP and V_x" if run.label else "F'_APP and V_x", fontsize=10)
            else:
                ax.set_title("T'_APP and V_theta", fontsize=10)
        axes[-1][j].set_xlabel("time [s]")
    if title:
        fig.suptitle(title, fontsize=11)
    return _save(fig, path)


def _align_zero(*axes) -> None:
    """Put y = 0 at the same height on twin axes (each range widened to include 0, then the
    lower limits lowered until the zero lines meet)."""
    ranges = []
    for ax in axes:
        lo, hi = ax.get_ylim()
        lo, hi = min(lo, 0.0), max(hi, 0.0)
        if hi - lo <= 0.0:
            hi = lo + 1.0
        ranges.append((lo, hi))
    f = max(-lo / (hi - lo) for lo, hi in ranges)  # the largest share of the range below 0
    if f > 0.95:
        return
    for ax, (lo, hi) in zip(axes, ranges):
        ax.set_ylim(min(lo, -f * hi / (1.0 - f)), hi)


def plot_trajectories(path: str | Path, runs: Sequence[Series], *, reference: Any = None,
                      title: str = "", styles: Sequence[str] | None = None) -> Path:
    """Fig. 4.12: the path of P of each run (world frame) over the reference path (green)."""
    fig, axes = _figure(1, 1, 7.0, 5.2, sharex=False)
    ax = axes[0][0]
    if reference is not None:
        pts = np.asarray(getattr(reference, "points", reference), dtype=float)
        ax.plot(pts[:, 0], pts[:, 1], color="tab:green", lw=6, alpha=0.35, solid_capstyle="round",
                label="reference path")
        ax.plot(pts[0, 0], pts[0, 1], "o", color="tab:green")
        ax.plot(pts[-1, 0], pts[-1, 1], "s", color="tab:green")
    for k, run in enumerate(runs):
        sl = _decimate(len(run.t))
        style = styles[k] if styles else "-"
        ax.plot(run.pose[sl, 0], run.pose[sl, 1], style, color=run.color, lw=1.6, label=run.label)
        ax.plot(run.pose[-1, 0], run.pose[-1, 1], "x", color=run.color, ms=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return _save(fig, path)


def plot_velocity_comparison(path: str | Path, runs: Sequence[Series], *, title: str = "",
                             styles: Sequence[str] | None = None) -> Path:
    """Fig. 4.15: V_x (top) and V_theta (bottom) of each run over time (thesis: solid with the
    estimate, dotted with the six-axis sensor's wrench)."""
    fig, axes = _figure(2, 1, 8.0, 5.0)
    for k, run in enumerate(runs):
        sl = _decimate(len(run.t))
        style = styles[k] if styles else "-"
        axes[0][0].plot(run.t[sl], run.twist[sl, 0], style, color=run.color, lw=1.3, label=run.label)
        axes[1][0].plot(run.t[sl], run.twist[sl, 2], style, color=run.color, lw=1.3, label=run.label)
    axes[0][0].set_ylabel("V_x [m/s]")
    axes[1][0].set_ylabel("V_theta [rad/s]")
    axes[1][0].set_xlabel("time [s]")
    for ax in (axes[0][0], axes[1][0]):
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11)
    return _save(fig, path)
