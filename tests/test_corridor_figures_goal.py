"""The corridor figure of issue 12: the push goal in the world (from Command.goal and
Command.pose when the core gives them, else from the robot-frame goal and the pose), where the
planner slowed (SHARED_LIMITED / SHARED_BLOCKED), the new log columns, and figs. 4.17-4.19 as
one command."""
from __future__ import annotations

import json
import math
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import forceguide as fg  # noqa: E402
from forceguide.experiments import corridor  # noqa: E402
from forceguide.experiments.corridor import CorridorLayout  # noqa: E402
from forceguide.experiments.corridor_figures import (draw_corridor_run,  # noqa: E402
                                                     plot_corridor_run)
from forceguide.sim.loop import goal_world  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def test_goal_world_from_the_odometry_frame():
    """The odometry frame is placed on the world by the first logged odometry pose: here the
    odometry started at the origin while the robot stood at (-0.6, 0.2) yawed 0.3 rad."""
    n = 5
    start = np.array([-0.6, 0.2, 0.3])
    c, s = math.cos(start[2]), math.sin(start[2])
    odom = np.column_stack([np.linspace(0, 0.4, n), np.zeros(n), np.zeros(n)])
    pose = np.column_stack([start[0] + c * odom[:, 0], start[1] + s * odom[:, 0], start[2] + odom[:, 2]])
    goal_odom = np.tile([2.5, 0.5, 0.1, 1.0], (n, 1))
    goal_odom[0, 3] = 0.0                           # not active yet: no goal
    out = goal_world(pose, np.full((n, 2), np.nan), goal_odom, odom)
    assert np.all(np.isnan(out[0]))
    expected = (start[0] + c * 2.5 - s * 0.5, start[1] + s * 2.5 + c * 0.5, 0.1 + start[2])
    assert out[1:] == pytest.approx(np.tile(expected, (n - 1, 1)))


def test_goal_world_falls_back_on_the_robot_frame_goal():
    pose = np.array([[1.0, 2.0, 0.5], [1.0, 2.0, 0.5]])
    goal = np.array([[2.0, 0.25], [0.0, 0.0]])       # rho, gamma; rho 0: no push, no goal
    nan4, nan3 = np.full((2, 4), np.nan), np.full((2, 3), np.nan)
    out = goal_world(pose, goal, nan4, nan3)
    assert out[0] == pytest.approx([1.0 + 2.0 * math.cos(0.75), 2.0 + 2.0 * math.sin(0.75), 0.75])
    assert np.all(np.isnan(out[1]))


def test_the_log_has_the_goal_and_pose_columns_and_the_figure_marks_them(tmp_path):
    """A short shared-control run: the SimLog carries Command.goal's odometry-frame fields and
    Command.pose (nan while the core has none), the figure draws the goal as it moved and the
    planner's marks."""
    result = corridor.simulate(seed=0, layout=1, time_limit=3.0)
    log = result.log
    n = len(log.t)
    assert log.goal_odom.shape == (n, 4) and log.odom_pose.shape == (n, 3)
    world = log.goal_world()
    assert world.shape == (n, 3) and np.isfinite(world[:, 0]).any()
    pushing = np.isfinite(world[:, 0])
    assert np.all(world[pushing, 0] > log.pose[pushing, 0] - 1e-9)  # ahead, toward the far end
    if np.isfinite(log.goal_odom[:, 0]).any():  # a core with the world-anchored goal: the same
        # place as the robot-frame goal (rho, gamma) puts it, seen from the true pose
        fallback = goal_world(log.pose, log.goal)
        both = pushing & np.isfinite(fallback[:, 0])
        assert both.any()
        assert np.max(np.hypot(*(world[both, :2] - fallback[both, :2]).T)) < 0.05
    png = plot_corridor_run(log, tmp_path / "c.png", layout=result.layout, spec=result.spec,
                            title="t")
    assert png.read_bytes()[:8] == PNG
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure()
    FigureCanvasAgg(figure)
    info = draw_corridor_run(figure.add_subplot(), log, layout=result.layout, spec=result.spec)
    assert info["goal_samples"] > 0
    assert info["limited_ticks"] == int(np.count_nonzero(log.shared & int(fg.SHARED_LIMITED)))


def test_the_figure_marks_where_the_planner_slowed(tmp_path):
    """A synthetic log: straight along x, the planner limiting for 1 s and blocking at the end;
    the goal in the odometry frame."""
    n = 3000
    t = np.arange(n) * 1e-3
    pose = np.column_stack([-0.6 + 0.3 * t, np.zeros(n), np.zeros(n)])
    shared = np.zeros(n, dtype=np.uint32)
    shared[1000:2000] = int(fg.SHARED_LIMITED)
    shared[2500:] = int(fg.SHARED_BLOCKED)
    odom = pose - pose[0]
    goal_odom = np.column_stack([odom[:, 0] + 2.5, np.zeros(n), np.zeros(n), np.ones(n)])
    log = SimpleNamespace(t=t, pose=pose, steer_angle=np.zeros((n, 4)), shared=shared,
                          goal=np.full((n, 2), np.nan), goal_odom=goal_odom, odom_pose=odom,
                          user_twist=np.tile([0.3, 0, 0], (n, 1)),
                          cmd_twist=np.tile([0.2, 0, 0], (n, 1)))
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure()
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    info = draw_corridor_run(ax, log, layout=CorridorLayout.of(4))
    assert info == {"goal_samples": 16, "limited_ticks": 1000, "blocked_ticks": 500}
    labels = ax.get_legend_handles_labels()[1]
    assert any("SHARED_LIMITED" in x for x in labels) and any("SHARED_BLOCKED" in x for x in labels)
    assert any("push goal" in x for x in labels)
    assert plot_corridor_run(log, tmp_path / "s.png", layout=CorridorLayout.of(4)).stat().st_size > 0


def test_thesis_figures_one_command(tmp_path):
    from forceguide.experiments import corridor_batches

    result = corridor_batches.thesis_figures(tmp_path, seed=0, time_limit=1.5)
    names = ["fig_4_17.png", "fig_4_18.png", "fig_4_19.png", "thesis_figures.png"]
    for name in names:
        assert (tmp_path / name).read_bytes()[:8] == PNG, name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [r["figure"] for r in summary["runs"]] == ["4.17", "4.18", "4.19"]
    # a thesis layout K, or obstacle positions (a "figure" corridor, layout -1)
    assert [r["layout"] if r["layout"] >= 0 else tuple(r["positions"]) for r in summary["runs"]] == \
        [k for _, k, *_ in corridor_batches.THESIS_FIGURES]
    assert all(r["person"] == "walker" and "way_exists" in r for r in summary["runs"])
    assert len(result.lines) == 4
