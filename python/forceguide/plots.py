"""Plots of a replay, drawn with matplotlib's Agg canvas (no display, no pyplot state)."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["plot_replay"]


def plot_replay(result: Mapping[str, np.ndarray], png_path: str | Path, title: str = "",
                applied: Mapping[str, np.ndarray] | None = None) -> Path:
    """Four stacked panels over time [s]: force fx [N], torque tz [N m], mode, and velocity
    (vx [m/s] left axis, wz [rad/s] right axis). ``result`` is a Controller.run dict;
    ``applied`` optionally holds the ground truth "fx" and "tz" (dashed). Returns the path."""
    t = np.asarray(result["t"])
    figure = Figure(figsize=(9, 8), layout="constrained")
    FigureCanvasAgg(figure)
    force, torque, mode, velocity = figure.subplots(4, 1, sharex=True)

    force.plot(t, result["fx"], label="estimated $F'_{APP}$ (fx)")
    torque.plot(t, result["tz"], color="tab:orange", label="estimated $T'_{APP}$ (tz)")
    if applied is not None:
        force.plot(t, applied["fx"], "k--", linewidth=0.8, label="applied")
        torque.plot(t, applied["tz"], "k--", linewidth=0.8, label="applied")
    force.set_ylabel("force fx [N]")
    torque.set_ylabel("torque tz [N m]")

    mode.step(t, result["mode"], where="post", color="tab:green")
    mode.set_ylabel("mode")
    mode.set_yticks([1, 2, 3], ["1 forward", "2 lateral", "3 rotation"])
    mode.set_ylim(0.5, 3.5)

    velocity.plot(t, result["vx"], color="tab:blue", label="vx [m/s]")
    velocity.set_ylabel("vx [m/s]")
    yaw = velocity.twinx()
    yaw.plot(t, result["wz"], color="tab:red", label="wz [rad/s]")
    yaw.set_ylabel("wz [rad/s]")
    lines = velocity.get_lines() + yaw.get_lines()
    velocity.legend(lines, [line.get_label() for line in lines], loc="upper right")
    velocity.set_xlabel("time [s]")

    for axes in (force, torque):
        axes.legend(loc="upper right")
    for axes in (force, torque, mode, velocity):
        axes.grid(True, alpha=0.3)
    if title:
        figure.suptitle(title)
    png_path = Path(png_path)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(png_path, dpi=100)
    return png_path
