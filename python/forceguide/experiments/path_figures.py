"""The path-following scenario's pictures: the trajectories, wrenches and velocities of the run
driven by the estimate and of the one driven by the six-axis sensor, and its animation."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from ..sim.people import ReferencePath

__all__ = ["path_figures", "path_video"]


def path_figures(out: Path, logs: dict[str, Any], path: ReferencePath, seed: int) -> list[str]:
    """The four figures of a run (file names in ``out``)."""
    from .figures import (Series, plot_trajectories, plot_velocity_comparison, plot_wrench_tracking,
                          plot_wrench_velocity)

    colors = {"estimate": "tab:blue", "truth": "tab:red"}
    label = {"estimate": "driven by F'_APP, T'_APP (estimate)",
             "truth": "driven by F_APP, T_APP (six-axis sensor)"}
    series = [Series.from_log(log, label[src], colors[src]) for src, log in logs.items()]
    styles = ["-" if src == "estimate" else ":" for src in logs]
    plot_trajectories(out / "path_trajectories.png", series, reference=path, styles=styles,
                      title=f"path following, seed {seed}: reference (green) and P")
    plot_wrench_tracking(out / "path_wrench.png", series, components=("fx", "tz"),
                         title="F'_APP, T'_APP (solid) and F_APP, T_APP (dotted)", shade_modes=False)
    plot_wrench_velocity(out / "path_wrench_velocity.png", series,
                         title="F'_APP with V_x, T'_APP with V_theta")
    plot_velocity_comparison(out / "path_velocity.png", series, styles=styles,
                             title="V_x and V_theta: estimate-driven (solid), sensor-driven (dotted)")
    return ["path_trajectories.png", "path_wrench.png", "path_wrench_velocity.png", "path_velocity.png"]


def path_video(log, out: Path, video: Path, path: ReferencePath, summary: dict[str, Any],
               timing: dict[str, Any]) -> str | None:
    """The run's animation, or None (and a note) when the video extra is missing."""
    try:
        from .video import render_for_run
    except ImportError as exc:
        summary["notes"].append(f"video not written: {exc}")
        return None
    video, timing["video_render_s"] = render_for_run(
        log, out, video, obstacles=(), reference_path=path,
        title=f"path following ({log.meta['wrench_source']}), seed {summary['seed']}")
    return str(video)
