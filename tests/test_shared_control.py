"""Secured shared control (section 4.5.5, fig. 4.9) in a flat world with an exact laser."""
from __future__ import annotations

import math

import numpy as np
import pytest

import forceguide as fg
from flatland import cast, clearance, drive, footprint_overlaps

WALL = [(2.0, -3.0, 2.0, 3.0)]


def test_pushed_straight_at_a_wall_it_slows_and_stops_in_front_without_a_sideways_dodge():
    rows = drive(WALL, push=10.0, seconds=10.0)
    x, y, yaw, v = rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4]
    assert not any(footprint_overlaps(p, WALL) for p in rows[:, 1:4])
    assert v.max() > 0.45                          # it went at the user's speed while far
    assert v[-1] < 0.03                            # and ends stopped (or creeping to a stop)
    # no dodge: less than 1 cm aside; the heading within 3 degrees (facing a flat wall, a shape
    # that turns a little runs a little longer before it, which the map, measured to the wall's
    # returns since issue 12, now resolves: the last 0.1 m bend the heading by 1.4 degrees)
    assert np.all(np.abs(y) < 0.01) and np.all(np.abs(yaw) < math.radians(3.0))
    gap = clearance(rows[-1, 1:4], WALL)
    assert 0.0 < gap < 0.5                         # in front of the wall, not far from it
    # A smooth approach, not a last-moment stop: the speed follows the time-to-collision bound
    # d / T (T = 1.5 s) down, one map cell (0.1 m / 1.5 s = 0.067 m/s) of quantisation at most.
    d_front = 2.0 - (x + 0.32)
    ttc = fg.LocalPlannerParams().time_to_collision
    assert np.all(np.diff(v) > -0.1)
    for d in (0.8, 0.6, 0.4):
        k = np.argmin(np.abs(d_front - d))
        assert v[k] < 0.5 and v[k] == pytest.approx(d / ttc, abs=0.15)


def door(offset: float, width: float = 1.2):
    """A wall at x = 2.5 with a door of `width` centred at y = offset."""
    lo, hi = offset - width / 2, offset + width / 2
    return [(2.5, -3.0, 2.5, lo), (2.5, hi, 2.5, 3.0)]


DOOR = door(offset=0.32)  # the straight line (footprint |y| <= 0.32) clips the lower jamb by 4 cm


@pytest.fixture(scope="module")
def doorway():
    """(ablation, shared control) runs pushed toward DOOR."""
    return (drive(DOOR, push=8.0, seconds=9.0, params=fg.ControllerParams()),
            drive(DOOR, push=8.0, seconds=9.0))


def test_pushed_toward_a_doorway_with_its_edge_in_the_path_it_never_touches_the_jamb(doorway):
    hits_without, rows = doorway
    assert any(footprint_overlaps(p, DOOR) for p in hits_without[:, 1:4])  # ablation
    assert not any(footprint_overlaps(p, DOOR) for p in rows[:, 1:4])


# Split from the safety test above. With issue 11 alone this run over-turned (yaw 0.80 rad)
# and stopped at the door (x = 2.44 m); passes again with issue 12's planner.
def test_pushed_toward_a_doorway_with_its_edge_in_the_path_it_corrects_slightly_and_passes(doorway):
    _, rows = doorway
    x, y, yaw = rows[:, 1], rows[:, 2], rows[:, 3]
    assert x[-1] > 3.0                                   # through the door
    at_door = np.argmin(np.abs(x - 2.5))
    assert 0.04 < y[at_door] < 0.5                       # shifted toward the opening ...
    assert np.abs(yaw[: at_door + 1]).max() < 0.35       # ... by a small correction (< 20 deg)


def test_a_stale_or_missing_scan_stops_forward_motion():
    rows = drive([], push=10.0, seconds=3.0, scan_every=None)  # never a scan
    assert np.all(rows[:, 4] == 0.0) and np.all(rows[:, 6].astype(int) & fg.SHARED_STALE_SCAN)
    # Scans at 10 Hz until 1.5 s, then none until 3.5 s. (Before issue 11: scans at 0 and 2.5 s
    # only, moving at 0.2-0.5 s; now a push from rest moves nothing for about 1 s: c_dwell, then
    # the wheels reconfigure at rest and motion waits for their measured angles.)
    last_scan, resume = 1.4, 3.5
    rows = drive([], push=10.0, seconds=4.0,
                 scan_when=lambda t: round(t * 1000) % 100 == 0 and (t < 1.5 or t >= resume))
    t, v = rows[:, 0], rows[:, 4]
    stale = last_scan + fg.SharedControlParams().scan_timeout
    assert v[(t > 1.2) & (t < stale)].min() > 0.1    # moving while the scan is fresh
    # once stale, the speed is brought to zero through MotionControl's two lags of tau = 50 ms
    # (a zero target: v0 (1 + s/tau) exp(-s/tau), below 1e-3 m/s after 10 tau): no longer within
    # 0.1 s, but never slower than the cascade and exactly zero after it
    tau = fg.MotionControlParams().speed_time_constant / 2
    after = (t > stale + 0.011) & (t < resume)
    s = t[after] - stale
    assert np.all(np.diff(v[after]) <= 0.0)
    assert np.all(v[after] <= 0.5 * (1 + s / tau) * np.exp(-s / tau) + 1e-9)
    assert np.all(v[(t > stale + 10 * tau) & (t < resume)] < 1e-3)
    assert np.all(v[(t > stale + 1.0) & (t < resume)] == 0.0)
    assert v[t > resume + 0.3].min() > 0.1             # and it goes again on a fresh scan


@pytest.mark.parametrize("bad", [math.nan, -1.0, 0.0, -math.inf])
def test_invalid_beams_are_ignored_and_counted(bad):
    ctl = fg.Controller()
    ranges, a0, a1, inc = cast((0, 0, 0), WALL)
    ranges[100:150] = bad
    stats = ctl.update_scan(ranges, a0, a1, inc)
    assert stats.accepted and stats.invalid == 50 and stats.valid == len(ranges) - 50


@pytest.mark.parametrize("ranges,why", [
    (np.array([]), "empty"),
    (np.full(683, math.nan), "no valid beam"),
    (np.full(600, 2.0), "beam count"),
])
def test_an_empty_wholly_invalid_or_inconsistent_scan_is_rejected_and_blocks(ranges, why):
    ctl = fg.Controller()
    stats = ctl.update_scan(ranges, -FOV2, FOV2, 2 * FOV2 / 682)
    assert not stats.accepted and why in stats.rejected_because
    assert ctl.occupancy_map.clearance(1.0, 0.0) == 0.0  # unknown is never free


FOV2 = math.radians(120.0)


def test_backward_motion_is_limited_to_the_unseen_speed_and_to_space_seen_free():
    """Pulled backward from the start in the open: never faster than the unseen speed, and never
    beyond what is known free -- behind the laser only the initial disc has been seen, so the
    platform stops before its body (0.386 m from P) leaves it."""
    params = fg.ControllerParams()
    params.shared_control.enabled = True
    rows = drive([], push=-20.0, seconds=4.0, params=params)
    v, x = rows[:, 4], rows[:, 1]
    assert v.min() >= -params.shared_control.unseen_speed - 1e-9
    assert v.min() < -0.02                                # it does back up
    outer = fg.robot_footprint(params.geometry, params.local_planner).outer
    assert 0.0 < -x[-1] < params.occupancy_map.initial_free_radius - outer
    assert np.all(np.abs(v[-100:]) < 1e-3)                # and stays stopped
