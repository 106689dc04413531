"""A flat world of wall segments for testing the shared control without the physics engine:
an exact laser (ray-segment intersection), ideal wheels, and a footprint-overlap check."""
from __future__ import annotations

import math

import numpy as np

import forceguide as fg
from test_controller import ideal_params, ideal_wheels, push_torques

FOV = math.radians(240.0)
BEAMS = 683
NO_RETURN = 100.0  # a reading beyond any range used here


def cast(pose, segments, laser=(0.27, 0.0), beams=BEAMS, fov=FOV, max_range=5.6):
    """Ranges of a laser at the robot pose (mounted where OccupancyMapParams.laser_position says by
    default) against segments (x0, y0, x1, y1); no hit reads
    NO_RETURN (beyond the range: the map's "no obstacle within range"; +inf is a blind beam)."""
    x, y, yaw = pose
    ox, oy = x + laser[0] * math.cos(yaw) - laser[1] * math.sin(yaw), y + laser[0] * math.sin(yaw) + laser[1] * math.cos(yaw)
    angles = yaw - fov / 2 + np.arange(beams) * fov / (beams - 1)
    dx, dy = np.cos(angles), np.sin(angles)
    ranges = np.full(beams, np.inf)
    for x0, y0, x1, y1 in segments:
        ex, ey = x1 - x0, y1 - y0
        den = dx * ey - dy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((x0 - ox) * ey - (y0 - oy) * ex) / den
            u = ((x0 - ox) * dy - (y0 - oy) * dx) / den
        hit = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
        ranges = np.where(hit & (t < ranges), t, ranges)
    ranges[ranges >= max_range] = NO_RETURN
    return ranges, -fov / 2, fov / 2, fov / (beams - 1)


def footprint_overlaps(pose, segments, half=0.32, step=0.005) -> bool:
    """True if any point of a segment lies inside the robot's footprint rectangle."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    for x0, y0, x1, y1 in segments:
        n = max(2, int(math.hypot(x1 - x0, y1 - y0) / step))
        px, py = np.linspace(x0, x1, n) - x, np.linspace(y0, y1, n) - y
        rx, ry = c * px + s * py, -s * px + c * py
        if np.any((np.abs(rx) <= half) & (np.abs(ry) <= half)):
            return True
    return False


def clearance(pose, segments, half=0.32) -> float:
    """Smallest distance from the footprint rectangle to the segments [m] (sampled)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    best = math.inf
    for x0, y0, x1, y1 in segments:
        n = max(2, int(math.hypot(x1 - x0, y1 - y0) / 0.005))
        px, py = np.linspace(x0, x1, n) - x, np.linspace(y0, y1, n) - y
        rx, ry = np.abs(c * px + s * py) - half, np.abs(-s * px + c * py) - half
        d = np.hypot(np.maximum(rx, 0), np.maximum(ry, 0))
        best = min(best, float(d.min()))
    return best


def drive(segments, push=10.0, torque=0.0, seconds=8.0, scan_every=100, params=None, pose=(0.0, 0.0, 0.0),
          scan_when=None):
    """Closed loop: a person pushes at P, the controller with shared control drives ideal wheels
    (the platform moves exactly as commanded; the wheels measure their commanded angles and, as
    test_controller.ideal_wheels says, the spin their steering causes), the laser scans at
    10 Hz (every `scan_every` ms, or at the times t [s] where `scan_when(t)` is true). Returns the
    poses, commanded twists and shared-control flags, one row per 10 ms."""
    if params is None:
        params = fg.ControllerParams()
        params.shared_control.enabled = True
    ctl = fg.Controller(ideal_params(params))
    g = params.geometry
    side = np.array([w.arm_side for w in g.wheels])
    frame = fg.Frame(np.zeros(4), np.asarray(ctl.last.wheels.steer_angle), np.zeros(4))
    pose = np.array(pose, dtype=float)
    rolling = np.zeros(4)
    accel = np.zeros(4)
    dt = 1e-3
    rows = []
    for k in range(int(round(seconds / dt))):
        if (scan_when(k * dt) if scan_when is not None else scan_every and k % scan_every == 0):
            ctl.update_scan(*cast(pose, segments))
        frame.steer_torque = push_torques(g, np.asarray(frame.steer_angle), push, torque) + side * params.estimator.c_acc * accel
        previous = rolling
        c = ctl.step(frame, dt)
        # measured = commanded, with the steering-coupled spin (issue 11's InputMonitor checks
        # the wheel speeds against one ICR: a wheel that steers without it is implausible)
        frame.steer_angle, frame.wheel_speed, rolling = ideal_wheels(g, c, frame.steer_angle, dt)
        accel = (rolling - previous) / dt
        v, w = c.twist.vx, c.twist.wz
        pose += dt * np.array([v * math.cos(pose[2]), v * math.sin(pose[2]), w])
        if k % 10 == 0:
            rows.append((k * dt, *pose, v, w, c.shared, int(c.mode)))
    return np.array(rows)
