"""Guidance around obstacles in closed loop (issue 12; thesis figs. 4.17-4.19): the simulated
blindfolded walker pushes toward the far end, the core's shared control takes the platform past
what is in its way, and stops it in front where the lattice (experiment code, not the
controller) proves no way exists. Every expectation is geometry: the obstacle boxes, the
corridor, the real footprint; collisions are MuJoCo contacts.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from forceguide.experiments import corridor
from forceguide.experiments.corridor import OBSTACLE_SIZE, position

CENTRE_BLOCKED = 1   # positions (0, 1, 3): an obstacle on the centre line at x = 1.2
BOTH_ROWS = 14       # positions (1, 3, 5): the centre lane blocked at the first row, a lane change
ROW_FULL = 0         # positions (0, 1, 2): the first row wall to wall, no way through


@pytest.fixture(scope="module")
def around():
    return corridor.simulate(seed=0, layout=CENTRE_BLOCKED, time_limit=30.0)


@pytest.fixture(scope="module")
def two_rows():
    return corridor.simulate(seed=0, layout=BOTH_ROWS, time_limit=30.0)


def _xy(sim):
    pose = sim.log.pose  # the true pose, world frame
    return pose[:, 0], pose[:, 1], pose[:, 2]


def test_a_push_at_a_centre_obstacle_goes_around_it_and_reaches_the_end(around):
    s = around.summary
    assert s["way_exists"] is True
    assert s["outcome"] == "reached_end" and s["collision"] is None
    x, y, _ = _xy(around)
    ox, oy = position(1)
    # Beside the obstacle P is off the line by more than the obstacle's half width plus the
    # robot's half width over its wheels: it went around, not through.
    beside = np.abs(x - ox) < OBSTACLE_SIZE[0] / 2
    half_robot = s["robot_width"] / 2
    assert np.all(np.abs(y[beside] - oy) > OBSTACLE_SIZE[1] / 2 + half_robot)
    assert s["min_clearance_any"] > 0.0


def test_after_the_obstacle_the_platform_heads_down_the_corridor_not_into_a_wall(around):
    """The intent is anchored in the world: once past, the platform turns back toward the far end
    (before issue 12 every run that left the centre lane ended 52-94 deg into a wall)."""
    x, _, yaw = _xy(around)
    past = x > position(1)[0] + 1.0
    assert past.any()
    assert np.max(np.abs(np.remainder(yaw[past] + math.pi, 2 * math.pi) - math.pi)) < math.radians(45)


def test_the_world_goal_stays_on_the_line_the_push_began_on(around):
    """The person pushes along the corridor: the goal the planner is given stays on the corridor
    axis while the platform swings 0.6 m aside (the log's world goal, in the corridor's frame)."""
    log = around.log
    goal = log.goal_world()
    active = log.goal_odom[:, 3] > 0.5
    x = log.pose[:, 0]
    moving = active & (x > 0.0) & (x < position(1)[0] + 0.5)
    assert moving.sum() > 100
    assert np.nanmax(np.abs(goal[moving, 1])) < 0.15


def test_a_lane_change_between_two_rows_is_made(two_rows):
    s = two_rows.summary
    assert s["outcome"] == "reached_end" and s["collision"] is None
    assert s["min_clearance_any"] > 0.0


def test_a_row_wall_to_wall_stops_it_in_front_without_contact():
    s = corridor.simulate(seed=0, layout=ROW_FULL, time_limit=20.0).summary
    assert s["way_exists"] is False
    assert s["outcome"] == "stopped" and s["collision"] is None
    # stopped before the row: P short of the boxes' near face by at least the chassis half length
    near_face = position(0)[0] - OBSTACLE_SIZE[0] / 2
    assert s["final_pose"][0] < near_face - 0.25


def test_with_encoder_noise_it_still_goes_around_without_contact():
    from forceguide.sim import SimParams

    s = corridor.simulate(seed=1, layout=CENTRE_BLOCKED, time_limit=30.0,
                          sim=SimParams().with_sensor_noise()).summary
    assert s["outcome"] == "reached_end" and s["collision"] is None


# Random corridors (``forceguide sim corridor --random 200 --seed 0``) that the lattice passes
# with 10 and 5 cm to spare and that the planner failed before issue 12's session 7 (the walker
# gave up in front of a box; each of them still does on 9eaccf4, the commit before): the
# planner's distances fell back to straight lines, its goal wavefront's way counted as a detour
# beyond max_detour (1.5 m) that was none.
#  - 83: 1.92 m wide, a 0.54 x 0.22 m box on the centre line. In 45 % of the scans while it
#    moved, the way crossed cells within 0.35 m (traversable) of the box or a wall, at 50x.
#    (Cells from 0.29 m, squeeze, on are tight now, 3x, not blocked: none.)
#  - 99: 2.53 m wide, five boxes, the way between two of them at 2.1-2.3 m: the same band.
#  - 193: 2.84 m wide, four boxes, two of them 0.45-0.8 m ahead at the start; the goal in their
#    shadow, whose unknown cells at 3x made the way a "detour" (the way's geometry now).
# (Corridor 10, a shadow too, passes with eq. 4.4's step and gives up with its edge blended,
# estimator.t_dz_blend: over the 200 the blend reaches 75 of 89 with >= 5 cm to spare, the step
# 73; a walker's 8 s patience in front of a box is an outcome near its edge.)
NARROW_WAYS = (83, 99, 193)


@pytest.fixture(scope="module", params=NARROW_WAYS)
def narrow(request):
    layout, sim_seed = corridor.random_layouts(max(NARROW_WAYS) + 1, 0)[request.param]
    return layout, corridor.simulate(seed=sim_seed, layout=layout, time_limit=30.0)


def test_a_way_the_fields_once_missed_is_taken_without_contact(narrow):
    layout, sim = narrow
    s = sim.summary
    assert s["way_exists"] is True
    assert s["outcome"] == "reached_end" and s["collision"] is None
    assert s["min_clearance_any"] > 0.0
    # it went around, not through: beside each box P is off it by more than the robot's half
    # width over its wheels
    x, y, _ = _xy(sim)
    for (cx, cy), (sx, sy, _) in layout.boxes:
        beside = np.abs(x - cx) < sx / 2
        assert np.all(np.abs(y[beside] - cy) > sy / 2 + s["robot_width"] / 2)
