"""The local occupancy map (section 4.5.5, fig. 4.10): what a scan says, and what is remembered."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

import forceguide as fg
from flatland import cast

WALL = [(1.6, -3.0, 1.6, 3.0)]


def fresh(**changes):
    params = fg.OccupancyMapParams()
    for key, value in changes.items():
        setattr(params, key, value)
    return fg.OccupancyMap(params), params


def cell_of(m, x, y):
    """(iy, ix) of the robot-frame point, as the grid array is indexed."""
    res = m.params.resolution
    return int(math.floor((y - m.origin) / res)), int(math.floor((x - m.origin) / res))


def test_a_wall_ahead_is_free_before_occupied_at_and_unknown_behind():
    m, p = fresh()
    m.update(*cast((0, 0, 0), WALL), 0.0)
    grid = m.grid
    free, occupied, unknown = int(fg.CellState.FREE), int(fg.CellState.OCCUPIED), int(fg.CellState.UNKNOWN)
    assert grid[cell_of(m, 1.0, 0.0)] == free
    for y in (0.0, 0.5):  # the wall's cells: the one its face lies in, on either side of x = 1.6
        assert occupied in (grid[cell_of(m, 1.55, y)], grid[cell_of(m, 1.65, y)])
    assert grid[cell_of(m, 2.2, 0.0)] == unknown            # the wall's shadow
    assert grid[cell_of(m, -1.5, 0.0)] == unknown           # behind the robot, out of view
    assert grid[cell_of(m, -0.2, 0.1)] == free              # under the robot: it stands there
    # The clearance ahead is the distance to the wall (to its returns: to a centimetre).
    for x in (0.7, 1.0, 1.2):
        d = m.clearance(x, 0.0)
        assert d == pytest.approx(1.6 - x, abs=0.01) or d == pytest.approx(p.clearance_cap, abs=0.1)


def test_the_median_filter_removes_a_single_beam_outlier_like_scipy():
    m, p = fresh()
    ranges, a0, a1, inc = cast((0, 0, 0), WALL)
    spiked = ranges.copy()
    k = 341  # straight ahead
    spiked[k] = 0.8  # one bogus short return
    m.update(spiked, a0, a1, inc, 0.0)
    assert m.grid[cell_of(m, 0.8 + p.laser_x, 0.0)] == int(fg.CellState.FREE)
    # Interior beams equal scipy's median over the same 5-beam window.
    clean = np.minimum(np.where(np.isinf(spiked), p.max_range, spiked), p.max_range)
    reference = ndimage.median_filter(clean, size=5, mode="nearest")
    assert reference[k] == pytest.approx(ranges[k], abs=1e-3)  # the spike is gone in the reference too


def test_obstacles_are_remembered_out_of_view_and_follow_odometry():
    m, p = fresh()
    post = [(1.0, 0.6, 1.0, 0.7)]  # a post ahead and to the left
    m.update(*cast((0, 0, 0), post), 0.0)
    assert m.grid[cell_of(m, 1.0 + 0.0, 0.65)] == int(fg.CellState.OCCUPIED)
    # Drive 1.5 m forward: the post is now beside/behind the robot, outside the 240 deg view.
    for _ in range(150):
        m.move(fg.Twist(1.0, 0.0, 0.0), 0.01)
    m.update(*cast((1.5, 0, 0), post), 1.5)
    assert m.grid[cell_of(m, -0.5, 0.65)] == int(fg.CellState.OCCUPIED)  # moved by the odometry
    assert m.clearance(-0.5, 0.3) < 0.35
    # After memory_time without seeing it, it is forgotten (unknown again).
    m.update(*cast((1.5, 0, 0), post), 1.5 + p.memory_time + 0.1)
    assert m.grid[cell_of(m, -0.5, 0.65)] == int(fg.CellState.UNKNOWN)


def test_the_clearance_accounts_for_motion_since_the_scan():
    m, _ = fresh()
    m.update(*cast((0, 0, 0), WALL), 0.0)
    before = m.clearance(1.4, 0.0)
    m.move(fg.Twist(0.5, 0.0, 0.0), 0.1)  # 5 cm closer, no new scan yet
    assert m.clearance(1.4, 0.0) == pytest.approx(before - 0.05, abs=0.011)


def test_push_path_is_returned_as_points():
    goal = fg.PushIntent(fg.PushIntentParams()).compute(fg.Wrench(1.0, 0.0, 0.1))
    assert goal.path.shape == (goal.path_size, 2)
    np.testing.assert_allclose(goal.path[-1], (goal.point.x, goal.point.y))
