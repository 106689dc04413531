"""Model / state / step from Python: Controller.snapshot(), restore() and set_params().

Properties, derived without the core: a snapshot restored (into the same controller or into a new
one of the same parameters) replays the same inputs to the bit; a snapshot or a parameter set of
other structural parameters is refused naming the field, an invalid set too, and nothing
changes; a new mass-damper acts from the next tick along the closed form of M v' + D v = F from
the velocity it had, v(t) = F/D + (v0 - F/D) exp(-D t / M), the pose and the clock kept."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

import forceguide as fg
from flatland import cast
from test_controller import IdealPlatform, ideal_params, ideal_wheels, push_torques

DT = 1e-3
# A corridor 2.6 m wide, a post 2.5 m ahead and a wall stub at 6 m: the planner bends the motion.
SEGMENTS = [(-3.0, 1.3, 12.0, 1.3), (-3.0, -1.3, 12.0, -1.3), (2.4, 0.1, 2.6, 0.4), (6.0, -1.3, 6.0, -0.4)]


def shared_on():
    params = ideal_params()
    shared = params.shared_control
    shared.enabled = True
    params.shared_control = shared
    return params


def push_at(k):
    """Forward, a deliberate turn, a release, a push again [N, N m]."""
    t = k * DT
    if t < 0.2 or 2.0 <= t < 2.4:
        return 0.0, 0.0
    if t < 2.0:
        return 14.0, 1.5 if 1.0 < t < 1.6 else 0.0
    return 12.0, -0.5


class Workload:
    """Ideal wheels (the platform moves as commanded) under the pushes above, a laser scanning
    the corridor every 50 ms from the platform's pose, one non-finite frame at 1.3 s. Its own
    state (wheels, pose) is copied by copy(), the controller's by snapshot()."""

    def __init__(self, controller):
        self.g = controller.params.geometry
        self.steer = np.asarray(controller.last.wheels.steer_angle, dtype=float).copy()
        self.speed = np.zeros(4)
        self.pose = np.zeros(3)
        self.seen = []  # (shared flags, faults, vx) of every tick, to show what a run went through

    def copy(self):
        other = copy.copy(self)
        other.steer, other.speed, other.pose, other.seen = self.steer.copy(), self.speed.copy(), self.pose.copy(), []
        return other

    def run(self, ctl, start, stop):
        """Ticks [start, stop) -> one row of float64 per tick: every Command field that matters."""
        rows = []
        for k in range(start, stop):
            if k % 50 == 0:
                stats = ctl.update_scan(*cast(self.pose, SEGMENTS))
                rows.append([float(stats.accepted), float(stats.returns)])
            fx, tz = push_at(k)
            torque = push_torques(self.g, self.steer, fx, tz) + 2e-3 * np.sin(0.37 * k + np.arange(4))
            if k == 1300:
                torque[1] = math.nan
            c = ctl.step(fg.Frame(torque, self.steer, self.speed), DT)
            rows.append(command_row(c))
            self.seen.append((c.shared, c.faults, c.twist.vx))
            self.steer, self.speed, _ = ideal_wheels(self.g, c, self.steer, DT)
            x, y, yaw = self.pose
            self.pose = self.pose + DT * np.array([c.twist.vx * math.cos(yaw), c.twist.vx * math.sin(yaw), c.twist.wz])
        return rows


def command_row(c):
    e, g, p = c.estimate, c.goal, c.plan
    row = [int(c.mode), c.twist.vx, c.twist.vy, c.twist.wz, c.user_twist.vx, c.user_twist.wz,
           *c.wheels.steer_angle, *c.wheels.wheel_speed, e.wrench.fx, e.wrench.fy, e.wrench.tz,
           e.residual, e.observable, *e.torque_filtered, *e.rolling_force, c.wrench.fx, c.wrench.tz,
           c.pose.x, c.pose.y, c.pose.yaw, c.odometry.vx, c.odometry.wz, g.rho, g.gamma, g.goal_x,
           g.goal_y, g.path_size, *np.asarray(g.path).ravel(), c.shared, p.twist.vx, p.twist.wz,
           p.found, p.evaluated, p.cost, p.free_distance, p.curvature, c.scan_age, c.faults,
           c.fault_wheels, c.status, c.odometry_residual]
    return [float(v) for v in row]


def bits(rows):
    """The rows as their bit patterns (NaN and -0 compared exactly)."""
    return [np.asarray(r, dtype=np.float64).view(np.uint64).tolist() for r in rows]


TICKS = 3500


def test_snapshot_restore_replays_bitwise_into_the_same_and_a_new_controller():
    params = shared_on()
    ctl = fg.Controller(params)
    work = Workload(ctl)
    head = work.run(ctl, 0, 1777)
    snapshot, plant = ctl.snapshot(), work.copy()
    assert snapshot.clock == pytest.approx(1.777)
    expected = work.run(ctl, 1777, TICKS)
    # The workload did what it is for: the planner ran and bent the motion, a fault came and went.
    shared, faults, vx = np.array(work.seen).T
    assert np.count_nonzero(shared.astype(int) & fg.SHARED_PLANNER) > 500
    assert np.count_nonzero(shared.astype(int) & fg.SHARED_LIMITED) > 0
    assert 0 < np.count_nonzero(faults) < 500
    assert vx.max() > 0.2

    ctl.restore(snapshot)
    again = plant.copy()
    assert bits(again.run(ctl, 1777, TICKS)) == bits(expected)

    fresh = fg.Controller(params)
    fresh.restore(copy.copy(snapshot))  # a copy restores as the original
    again = plant.copy()
    assert bits(again.run(fresh, 1777, TICKS)) == bits(expected)


def test_restore_refuses_a_snapshot_of_other_structural_parameters():
    params = shared_on()
    source = fg.Controller(params)
    Workload(source).run(source, 0, 300)
    snapshot = source.snapshot()
    other = shared_on()
    grid = other.occupancy_map
    grid.resolution = 0.05
    other.occupancy_map = grid
    target, twin = fg.Controller(other), fg.Controller(other)
    wt, ww = Workload(target), Workload(twin)
    wt.run(target, 0, 200), ww.run(twin, 0, 200)
    with pytest.raises(ValueError, match=r"OccupancyMapParams\.resolution.*structural"):
        target.restore(snapshot)
    assert bits(wt.run(target, 200, 800)) == bits(ww.run(twin, 200, 800))  # nothing changed


def test_set_params_refuses_invalid_and_structural_sets_and_changes_nothing():
    params = shared_on()
    ctl, twin = fg.Controller(params), fg.Controller(params)
    wc, wt = Workload(ctl), Workload(twin)
    wc.run(ctl, 0, 900), wt.run(twin, 0, 900)
    invalid = shared_on()
    ma = invalid.motion_assistance
    ma.d_ttf = -1.0
    invalid.motion_assistance = ma
    with pytest.raises(ValueError, match=r"MotionAssistanceParams\.d_ttf"):
        ctl.set_params(invalid)
    structural = shared_on()
    geometry = structural.geometry
    geometry.wheel_radius *= 1.1
    structural.geometry = geometry
    with pytest.raises(ValueError, match=r"Geometry\.wheel_radius.*structural"):
        ctl.set_params(structural)
    assert ctl.params.motion_assistance.d_ttf == params.motion_assistance.d_ttf
    assert bits(wc.run(ctl, 900, 2500)) == bits(wt.run(twin, 900, 2500))


def test_set_params_acts_from_the_next_tick_along_the_closed_form_keeping_the_state():
    ctl = fg.Controller(ideal_params())
    push = fg.Wrench(3.0, 0.0, 0.0)
    platform = IdealPlatform(ctl, 0.0)
    platform.fx = 0.0  # the wrench comes from elsewhere (step_with_wrench): exactly F

    def tick():
        c = ctl.step_with_wrench(platform.frame(), push, DT)
        platform.follow(c)
        return c

    moving_since = None
    for k in range(8000):
        c = tick()
        assert c.faults == 0
        if moving_since is None and c.mode == fg.Mode.FORWARD and not c.status & fg.STATUS_ALIGNING:
            moving_since = k
        if moving_since is not None and k >= moving_since + 1500:
            break
    v0, x0, clock = ctl.last.user_twist.vx, ctl.last.pose.x, ctl.clock
    assert 0.1 < v0 < 0.95 * push.fx / ctl.params.motion_assistance.d_ttf  # under way, still rising

    retuned = ideal_params()
    ma = retuned.motion_assistance
    ma.m_ttf, ma.d_ttf = 6.0, 15.0  # F/D = 0.2 m/s: it now slows toward that
    retuned.motion_assistance = ma
    ctl.set_params(retuned)
    assert ctl.params.motion_assistance.d_ttf == 15.0
    assert ctl.last.user_twist.vx == v0 and ctl.clock == clock

    F, M, D = push.fx, 6.0, 15.0
    x = x0
    for n in range(1, 1001):
        c = tick()
        assert c.faults == 0 and not c.status & fg.STATUS_ALIGNING and c.mode == fg.Mode.FORWARD
        expected = F / D + (v0 - F / D) * math.exp(-D * n * DT / M)
        assert c.user_twist.vx == pytest.approx(expected, rel=1e-9, abs=1e-12), n
        assert 0.0 < c.pose.x - x < 0.6 * DT, n  # the pose goes on from where it was
        x = c.pose.x
    assert ctl.clock == pytest.approx(clock + 1.0, abs=1e-9)


def _changes(p):
    """Other values of key p, to try in turn until one is valid: the default moved up or down by
    a few percent, an integer by 2 (an odd window stays odd), a flag flipped, another choice."""
    v = p.default
    if isinstance(v, bool):
        return [not v]
    if isinstance(v, int):
        return [v + 2, v - 2]
    if isinstance(v, float):
        return [v * 1.05, v * 0.95] if v != 0.0 else [0.01]
    if isinstance(v, str):
        return ["butterworth" if v != "butterworth" else "chebyshev1"]
    if p.kind == "4 signs":
        return [[-s for s in v]]
    return [[x * f if x != 0.0 else 0.01 for x in v] for f in (1.05, 0.95)]


def _changed_params(p, loads_config, ConfigError):
    for value in _changes(p):
        try:
            return loads_config(f"[{p.section}]\n{p.key} = {_toml(value)}\n").to_params()
        except ConfigError:
            continue
    raise AssertionError(f"no valid other value of {p.name} to try")


def _toml(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(x) for x in value) + "]"
    return repr(value)


def test_the_configurations_structural_keys_are_the_cores():
    """config.STRUCTURAL (docs/parameters.md, the ROS parameters' read-only flags) and the core's
    require_same_structure agree key by key: a running controller takes a change of every key
    of the core but exactly those, which it refuses naming them structural."""
    from forceguide.config import SCHEMA, STRUCTURAL, ConfigError, core_field, loads_config

    base = fg.load_config().to_params()
    checked = 0
    for p in SCHEMA:
        if core_field(p) is None and p.section != "geometry":
            continue  # not the core's (the DEAs' damping, the ROS graph's, the sample rate)
        params = _changed_params(p, loads_config, ConfigError)
        ctl = fg.Controller(base)
        if p.name in STRUCTURAL:
            with pytest.raises(ValueError, match="structural"):
                ctl.set_params(params)
        else:
            ctl.set_params(params)  # taken, from the next tick
        checked += 1
    assert checked > 140  # every key of the core (148 today)
    assert all(name in {p.name for p in SCHEMA} for name in STRUCTURAL)


def test_ros_parameters_are_live_exactly_where_the_core_takes_a_change():
    """On a running graph a key is settable (ros2 param set) iff the core takes a change of it:
    a key of the core that is not structural. The others are read-only, the reason and how to
    change them (a restart) in their descriptor."""
    from forceguide.config import SCHEMA, STRUCTURAL, core_field
    from forceguide.ros.params import live, read_only_reason

    for p in SCHEMA:
        assert live(p) == (core_field(p) is not None and p.name not in STRUCTURAL), p.name
        if not live(p):
            reason = read_only_reason(p)
            assert "read-only" in reason and "restart" in reason, p.name
            if p.name in STRUCTURAL:
                assert STRUCTURAL[p.name] in reason
    assert live(next(p for p in SCHEMA if p.name == "motion_assistance.d_ttf"))
    assert not live(next(p for p in SCHEMA if p.name == "occupancy_map.resolution"))
    assert not live(next(p for p in SCHEMA if p.name == "ros.scan_delay"))  # the graph's own


def test_only_the_graphs_nodes_declare_live_parameters():
    """The graph's nodes (whose on-set callback takes a change) declare the live keys settable;
    any other node (the simulator's) declares every key read-only, so that a set is refused,
    never accepted and then ignored."""
    pytest.importorskip("rcl_interfaces")
    from forceguide.config import SCHEMA
    from forceguide.ros.params import declare_sections, live

    class Node:
        def __init__(self):
            self.read_only = {}

        def declare_parameter(self, name, value, descriptor):
            self.read_only[name] = descriptor.read_only

    config = fg.load_config()
    sections = ("dea", "motion_assistance", "occupancy_map")
    graph, other = Node(), Node()
    declare_sections(graph, sections, config, settable_live=True)
    declare_sections(other, sections, config)
    keys = [p for p in SCHEMA if p.section in sections]
    assert graph.read_only == {p.name: not live(p) for p in keys}
    assert other.read_only == {p.name: True for p in keys}
    assert not graph.read_only["dea.k"] and other.read_only["dea.k"]  # the estimator's K is live


def test_an_event_drivers_snapshot_replays_its_waiting_scans_bitwise():
    """The EventDriver's snapshot holds the scans still waiting for their slot and the time
    reference: restored with the controller's into a new pair, the same events give the same
    Commands, to the bit."""
    params = shared_on()
    driver_params = fg.EventDriverParams()
    driver_params.scan_delay = 0.03

    def events(driver, work, start, stop):
        rows = []
        for k in range(start, stop):
            stamp = 10**9 + k * 10**6
            if k % 40 == 0:
                driver.push_scan(stamp, driver.slot(stamp), *cast(work.pose, SEGMENTS))
            fx, tz = push_at(k)
            torque = push_torques(work.g, work.steer, fx, tz) + 2e-3 * np.sin(0.37 * k + np.arange(4))
            c = driver.joint_state(stamp, fg.Frame(torque, work.steer, work.speed), 1e-3)
            rows.append(command_row(c) + [driver.last_dt, driver.waiting])
            work.steer, work.speed, _ = ideal_wheels(work.g, c, work.steer, DT)
            x, y, yaw = work.pose
            work.pose = work.pose + DT * np.array([c.twist.vx * math.cos(yaw), c.twist.vx * math.sin(yaw), c.twist.wz])
        return rows

    ctl = fg.Controller(params)
    driver = fg._core.EventDriver(ctl, driver_params)
    work = Workload(ctl)
    events(driver, work, 0, 1215)
    assert driver.waiting > 0  # a scan waits for its slot at the snapshot
    state, driver_state, plant = ctl.snapshot(), driver.snapshot(), work.copy()
    expected = events(driver, work, 1215, 2400)

    fresh = fg.Controller(params)
    fresh_driver = fg._core.EventDriver(fresh, driver_params)
    fresh.restore(state)
    fresh_driver.restore(copy.copy(driver_state))
    assert bits(events(fresh_driver, plant, 1215, 2400)) == bits(expected)
