"""The closed loop: a person pushes the simulated platform, the real ``Controller`` drives it.

Rates (defaults): control and DEA/encoder sampling 1 kHz -- the rate the estimator's filters
were designed for (``estimator.sample_rate_hz``); physics ``SimParams.timestep`` = 1 ms, i.e. one
MuJoCo step per tick (a smaller step divides the tick: 0.5 ms -> 2 steps, the Controller's set
points and the push held over the tick while the platform's set-point lag, DEA profile and the
push's direction are refreshed every step); laser 10 Hz (``LaserParams.rate_hz``).

One tick at t = k * dt:

1. the person is asked for its push at t (``person(t, loop) -> Push | None``; returning the
   same object as before costs nothing, a new one is converted once);
2. if a scan is due, the laser casts one (``on_scan(t, ranges, loop)`` gets it) and the
   robot-obstacle clearance is measured;
3. the wheel states are sampled into the ``Frame`` (torque = DEA torque over the last step +
   bias + noise);
4. ``Controller.step(frame, dt)`` (or ``step_with_wrench`` with the true wrench, see
   ``wrench_source``) -> ``Command``; its ``WheelCommand`` goes to the platform;
5. the row of the log is written: everything is "at t" -- the state sampled at t, the command
   computed from it, and the push applied from t to t + dt (``wrench_true``);
6. the physics advances by dt.

So the estimate at t can only react to pushes before t: a step push shows at least one tick of
delay, which is part of the measured delay, not an artefact to subtract.

Determinism: MuJoCo is deterministic; all randomness comes from one ``numpy.random.SeedSequence``
(seed) spawned into the torque noise, the laser noise and the person's generator.

Speed (this machine, one core, best of several runs: its speed varies by up to 1.5x): the bare
model 115k steps/s, ``Platform.step`` 100k steps/s, the closed loop with the Controller and a
10 Hz laser 40x real time (:func:`forceguide.sim.speed.measure_speed`). In the corridor (obstacles, walls, shared
control) a tick costs ~45-50 us, ~20x: Controller.step with its planner (11-23 us a tick on
average) and mj_step with the obstacles' contacts (~13 us) take more than half of it, which caps
the loop at ~35x whatever the Python costs. The per-tick Python is kept to plain floats: cached
views into MjData and into the core's Command (which the Controller overwrites in place), one
``struct.pack_into`` per log row, the true wrench of a robot-frame push computed once per push,
and one collision check per physics state (``SimLoop.collision``, which a ``stop`` callback can
read instead of checking again).
"""
from __future__ import annotations

import math
import struct
import time
from typing import Any, Callable

import numpy as np

from .lidar import Laser
from .log import SCALAR_COLUMNS, WHEEL_COLUMNS, SimLog, goal_world
from .model import SimParams
from .platform import Platform, Push

__all__ = ["SimLoop", "SimLog", "ConstantPush", "goal_world"]


class ConstantPush:
    """A person who pushes with a constant :class:`Push` from ``start`` to ``stop`` [s]."""

    def __init__(self, push: Push, start: float = 0.0, stop: float = math.inf):
        self.push, self.start, self.stop = push, start, stop

    def __call__(self, t: float, loop: "SimLoop") -> Push | None:
        return self.push if self.start <= t < self.stop else None


class SimLoop:
    """Platform + Controller + laser + person, stepped at the control rate.

    ``config``: a ``forceguide.Config`` (or ``ControllerParams``, or None for the defaults),
    used for both the platform's model and the controller -- one source of geometry.
    ``person``: ``callable(t, loop) -> Push | None`` (optionally with ``reset(rng)``).
    ``on_scan``: ``callable(t, ranges, loop)`` at every scan (a planner hooks in here).
    ``controller``: defaults to ``forceguide.Controller(config)``; anything with
    ``step(frame, dt) -> Command`` and ``reset()``.
    ``laser``: False for none (faster when no obstacle matters). ``keep_scans``: log every scan
    and, when there is an ``on_scan`` hook and the controller has an ``occupancy_map``, its grid
    right after the hook (what a rosbag2 log of the run publishes as /local_costmap).
    ``wrench_source``: "estimate" (the Controller estimates the push from the steering torques,
    as in real use) or "truth" (``Controller.step_with_wrench`` with the applied wrench at P, the
    thesis's six-axis-sensor runs of section 4.6.1; the log's wrench_est still holds the
    estimate).
    """

    def __init__(self, config: Any = None, *, sim: SimParams | None = None, obstacles=(),
                 person: Callable[[float, "SimLoop"], Push | None] | None = None,
                 controller: Any = None, seed: int = 0, pose=(0.0, 0.0, 0.0),
                 control_rate_hz: float = 1000.0, laser: bool = True, keep_scans: bool = False,
                 on_scan: Callable[[float, np.ndarray, "SimLoop"], None] | None = None,
                 platform: Platform | None = None, wrench_source: str = "estimate",
                 faults=None):
        import forceguide as fg

        if wrench_source not in ("estimate", "truth"):
            raise ValueError(f"wrench_source must be 'estimate' or 'truth', got {wrench_source!r}")
        self.wrench_source = wrench_source

        if config is None:
            config = fg.load_config()
        self.config = config
        seeds = np.random.SeedSequence(seed).spawn(3)
        self.seed = seed
        self.platform = platform or Platform(config, sim, obstacles, pose=pose,
                                             seed=int(seeds[0].generate_state(1)[0]))
        if platform is not None:
            self.platform.reset(seed=int(seeds[0].generate_state(1)[0]))
        self.controller = controller if controller is not None else fg.Controller(config)
        self.dt = 1.0 / control_rate_hz
        substeps = self.dt / self.platform.timestep
        self.substeps = int(round(substeps))
        if self.substeps < 1 or abs(substeps - self.substeps) > 1e-6:
            raise ValueError(f"the control period {self.dt} s must be a whole number of physics "
                             f"steps ({self.platform.timestep} s)")
        self.laser = Laser(self.platform, seed=int(seeds[1].generate_state(1)[0])) if laser else None
        self.keep_scans = keep_scans
        self.on_scan = on_scan
        #: a FaultInjector (forceguide.sim.faults), or a sequence of Faults, or None
        if faults is not None and not hasattr(faults, "frame"):
            from .faults import FaultInjector

            faults = FaultInjector(faults, seed=int(np.random.SeedSequence([seed, 7]).generate_state(1)[0]))
        self.faults = faults
        self.person = person
        self.person_rng = np.random.default_rng(seeds[2])
        if person is not None and hasattr(person, "reset"):
            person.reset(self.person_rng)
        self.frame = fg.Frame()
        self.command = None
        #: whether a robot geom touches an obstacle in the current state (Platform.in_collision,
        #: refreshed after every tick's physics by run(): a ``stop`` callback may read it)
        self.collision = False
        self.last_scan: np.ndarray | None = None
        self.t = 0.0
        self.tick = 0
        self._next_scan = 0.0

    # ------------------------------------------------------------------------------- run

    def run(self, duration: float, stop: Callable[["SimLoop"], bool] | None = None) -> SimLog:
        """Run for ``duration`` seconds of simulated time (or until ``stop(loop)`` is true,
        checked every tick) from the current state; returns the log of this run."""
        import mujoco

        n = int(round(duration / self.dt))
        ncol = len(SCALAR_COLUMNS)
        width = ncol + 4 * len(WHEEL_COLUMNS)
        rows = np.zeros((n, width))
        # one row per tick written straight into ``rows``'s memory: struct.pack_into converts
        # the Python numbers to float64 exactly as a numpy row assignment does, at half the cost
        pack_row = struct.Struct(f"{width}d").pack_into
        row_buffer = memoryview(rows).cast("B") if n else None
        row_bytes = 8 * width
        laser = self.laser
        n_scan_max = 0 if laser is None else int(math.ceil(duration / laser.period)) + 1
        scan_t = np.zeros(n_scan_max)
        clearance = np.zeros(n_scan_max)
        scans = np.zeros((n_scan_max, laser.params.beams)) if (laser and self.keep_scans) else None
        occupancy = getattr(self.controller, "occupancy_map", None)
        grid_shape = None
        if scans is not None and self.on_scan is not None and occupancy is not None:
            grid_shape = np.shape(occupancy.grid)
        maps = np.zeros((n_scan_max, *grid_shape), dtype=np.uint8) if grid_shape else None
        n_scan = 0
        platform, controller, frame, person = self.platform, self.controller, self.frame, self.person
        d = platform.data
        m = platform.model
        mj_step = mujoco.mj_step
        # the physics step and the actuation inline, unless a subclass replaces them
        inline_step = type(platform).step is Platform.step
        update_controls = platform._update_controls
        sense = platform.sense
        if type(platform).apply_command is Platform.apply_command:
            command = platform._command
        else:
            def command(steer, speed):
                platform.apply_command(steer_angle=steer, wheel_speed=speed)
        true_wrench = platform.true_wrench
        in_collision = platform.in_collision
        set_push = platform.set_push
        on_scan = self.on_scan
        faults = self.faults
        q7, v6 = d.qpos[0:7], d.qvel[0:6]  # live views: free joint's position, velocity
        dt, substeps = self.dt, self.substeps
        has_obstacles = platform.obstacle_geoms.size > 0
        scan_period = laser.period if laser else math.inf
        next_scan = self._next_scan if laser else math.inf
        tick0 = self.tick
        current_push = platform.push
        use_truth = self.wrench_source == "truth"
        step = controller.step_with_wrench if use_truth else controller.step
        truth = _core_wrench()
        core_command = _core_command_type()  # read through objects fetched once (see below)
        last_cmd = None
        no_push = (0.0, 0.0, 0.0)
        no_goal = _NoGoal()
        no_goal_xy, no_pose = _NoGoalXY(), _NoPose()
        atan2, cos, sin, nan = math.atan2, math.cos, math.sin, math.nan
        # the state at the start: does the robot touch an obstacle? (then after every step)
        self.collision = collided = has_obstacles and in_collision()
        wall0 = time.perf_counter()
        k = 0
        for k in range(n):
            t = (tick0 + k) * dt
            self.t = t
            # 1. the person
            if person is not None:
                push = person(t, self)
                if push is not current_push:
                    set_push(push)
                    current_push = push
            # 2. the laser
            if t + 1e-9 >= next_scan:
                ranges = laser.scan()
                if faults is not None:
                    ranges = faults.scan(t, ranges)  # None: the scan never arrives
                next_scan += scan_period
                self._next_scan = next_scan
                if ranges is not None:
                    self.last_scan = ranges
                    scan_t[n_scan] = t
                    clearance[n_scan] = platform.clearance() if has_obstacles else math.inf
                    if scans is not None:
                        scans[n_scan] = ranges
                    n_scan += 1
                    if on_scan is not None:
                        on_scan(t, ranges, self)
                        if maps is not None:
                            maps[n_scan - 1] = controller.occupancy_map.grid
            # 3.-4. sense, control, actuate (the true wrench: a robot-frame push's is computed
            # once by set_push, a world-frame push's turns with the robot)
            wt = true_wrench() if current_push is not None else no_push
            torque, angle, speed = sense()
            if faults is not None:
                torque, angle, speed = faults.frame(t, torque, angle, speed)
            frame.steer_torque = torque
            frame.steer_angle = angle
            frame.wheel_speed = speed
            dt_c = dt if faults is None else faults.dt(t, dt)
            if use_truth:
                truth.fx, truth.fy, truth.tz = wt
                cmd = step(frame, truth, dt_c)
            else:
                cmd = step(frame, dt_c)
            self.command = cmd
            if cmd is not last_cmd:
                # The core's Controller returns its own Command, overwritten in place by every
                # step: its fields (and the numpy views on its wheel arrays) are read through
                # objects fetched once. Anything else is read afresh every tick.
                last_cmd = cmd
                if type(cmd) is core_command:
                    wc = cmd.wheels
                    steer_view, speed_view = wc.steer_angle, wc.wheel_speed
                    estimate = cmd.estimate
                    est, tw, ut, od = estimate.wrench, cmd.twist, cmd.user_twist, cmd.odometry
                    goal, used = cmd.goal, cmd.wrench
                    # the world-anchored goal and the odometry pose (issue 12), if this core's
                    # Command has them
                    goal_xy = goal if hasattr(goal, "goal_x") else no_goal_xy
                    odom_pose = getattr(cmd, "pose", None)
                    if odom_pose is None or not hasattr(odom_pose, "yaw"):
                        odom_pose = no_pose
                else:
                    last_cmd = None
            if last_cmd is None:
                wc = cmd.wheels
                steer_view, speed_view = wc.steer_angle, wc.wheel_speed
                estimate = cmd.estimate
                est, tw, ut, od = estimate.wrench, cmd.twist, cmd.user_twist, cmd.odometry
                goal = getattr(cmd, "goal", no_goal)
                used = getattr(cmd, "wrench", est)
                shared = getattr(cmd, "shared", 0)
                goal_xy = goal if hasattr(goal, "goal_x") else no_goal_xy
                odom_pose = getattr(cmd, "pose", None)
                if odom_pose is None or not hasattr(odom_pose, "yaw"):
                    odom_pose = no_pose
            else:
                shared = cmd.shared
            cmd_steer, cmd_speed = steer_view.tolist(), speed_view.tolist()
            command(cmd_steer, cmd_speed if faults is None else faults.command(t, cmd_speed))
            # 5. log
            # yaw from the quaternion of the state at t (xmat is one step older); the twist in
            # the robot frame by the heading alone (the platform stays level to ~1e-3 rad)
            x, y, _, qw, qx, qy, qz = q7.tolist()
            yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            c, s = cos(yaw), sin(yaw)
            vx, vy, _, _, _, wz = v6.tolist()
            pack_row(row_buffer, k * row_bytes,
                     t, x, y, yaw, c * vx + s * vy, -s * vx + c * vy, wz,
                     *wt, est.fx, est.fy, est.tz, int(cmd.mode),
                     tw.vx, tw.vy, tw.wz, ut.vx, ut.vy, ut.wz, od.vx, od.vy, od.wz,
                     cmd.status, cmd.faults, collided, shared, goal.rho, goal.gamma,
                     getattr(estimate, "observable", 7), used.fx, used.fy, used.tz,
                     goal_xy.goal_x, goal_xy.goal_y, goal_xy.heading, goal_xy.active,
                     odom_pose.x, odom_pose.y, odom_pose.yaw, getattr(estimate, "residual", nan),
                     *torque, *angle, *speed, *cmd_steer, *cmd_speed)
            # 6. physics
            if inline_step:
                for _ in range(substeps):
                    update_controls()
                    mj_step(m, d)
            else:
                platform.step(substeps)
            if has_obstacles:
                self.collision = collided = in_collision()
            if stop is not None and stop(self):
                k += 1
                break
        else:
            k = n
        wall = time.perf_counter() - wall0
        del row_buffer  # release the export of rows's memory
        self.tick = tick0 + k
        self.t = self.tick * dt
        rows = rows[:k]
        wheels = rows[:, ncol:].reshape(k, len(WHEEL_COLUMNS), 4).transpose(1, 0, 2)
        sim_time = k * dt
        log = SimLog(
            t=rows[:, 0].copy(), pose=rows[:, 1:4].copy(), twist=rows[:, 4:7].copy(),
            wrench_true=rows[:, 7:10].copy(), wrench_est=rows[:, 10:13].copy(),
            mode=rows[:, 13].astype(np.int8), cmd_twist=rows[:, 14:17].copy(),
            user_twist=rows[:, 17:20].copy(), odometry=rows[:, 20:23].copy(),
            status=rows[:, 23].astype(np.uint32), faults=rows[:, 24].astype(np.uint32),
            collision=rows[:, 25].astype(bool),
            shared=rows[:, 26].astype(np.uint32), goal=rows[:, 27:29].copy(),
            observable=rows[:, 29].astype(np.uint8), wrench_used=rows[:, 30:33].copy(),
            goal_odom=rows[:, 33:37].copy(), odom_pose=rows[:, 37:40].copy(),
            residual=rows[:, 40].copy(),
            steer_torque=wheels[0].copy(), steer_angle=wheels[1].copy(),
            wheel_speed=wheels[2].copy(), cmd_steer=wheels[3].copy(),
            cmd_wheel_speed=wheels[4].copy(),
            scan_t=scan_t[:n_scan].copy(), scans=None if scans is None else scans[:n_scan].copy(),
            clearance=clearance[:n_scan].copy(),
            maps=None if maps is None else maps[:n_scan].copy(),
            meta={"dt": dt, "physics_timestep": platform.timestep, "substeps": substeps,
                  "seed": self.seed, "sim_time": sim_time, "wall_time": wall,
                  "wrench_source": self.wrench_source,
                  "real_time_factor": sim_time / wall if wall > 0 else math.inf,
                  "laser_rate_hz": None if laser is None else laser.params.rate_hz,
                  "beams": None if laser is None else laser.params.beams,
                  "laser": None if laser is None else laser.describe(),
                  "map": None if maps is None else _map_meta(occupancy),
                  "shared_control_enabled": _shared_control_enabled(controller)},
        )
        return log


class _NoGoal:
    """The goal of a Command that has none."""

    rho = gamma = math.nan


class _NoGoalXY:
    """The odometry-frame goal of a Command whose goal has no goal_x, goal_y, heading, active."""

    goal_x = goal_y = heading = active = math.nan


class _NoPose:
    """The odometry pose of a Command that has none."""

    x = y = yaw = math.nan


def _map_meta(occupancy) -> dict[str, Any]:
    """Geometry of the occupancy grids kept in the log: cell [iy, ix] spans origin + (ix, iy)
    x resolution in the robot frame at the scan [m]."""
    return {"resolution": float(occupancy.params.resolution), "cells": int(occupancy.cells_per_side),
            "origin": float(occupancy.origin)}


def _shared_control_enabled(controller) -> bool | None:
    """Whether the controller ran with shared control (None: it does not say)."""
    try:
        return bool(controller.params.shared_control.enabled)
    except AttributeError:
        return None


def _core_wrench():
    from forceguide import _core

    return _core.Wrench()


def _core_command_type():
    from forceguide import _core

    return _core.Command
