"""A simulator run's time series (:class:`SimLog`): its per-tick columns, in the order
:class:`~forceguide.sim.loop.SimLoop` writes them, and the push goal placed in the world.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["SimLog", "goal_world", "SCALAR_COLUMNS", "WHEEL_COLUMNS"]

# Scalar columns of the per-tick log, in order.
SCALAR_COLUMNS = (
    "t",
    "x", "y", "yaw",                      # pose of P in the world
    "vx", "vy", "wz",                     # true twist, robot frame
    "fx_true", "fy_true", "tz_true",      # applied wrench at P, robot frame
    "fx_est", "fy_est", "tz_est",         # the controller's estimate
    "mode",
    "cmd_vx", "cmd_vy", "cmd_wz",         # the safe twist sent to the platform
    "user_vx", "user_vy", "user_wz",      # MotionAssistance's twist
    "odo_vx", "odo_vy", "odo_wz",         # the controller's odometry
    "status", "faults", "collision",
    "shared",                             # SharedControl's SHARED_* flags
    "goal_rho", "goal_gamma",             # PushIntent's goal (nan: the Command has none)
    "observable",                         # WrenchEstimate.observable: AXIS_* bits reported
    "fx_used", "fy_used", "tz_used",      # Command.wrench: the wrench the tick acted on
    "goal_x", "goal_y", "goal_heading", "goal_active",  # Command.goal in odometry (nan: none)
    "odom_x", "odom_y", "odom_yaw",       # Command.pose: the odometry pose (nan: none)
    "residual",                           # WrenchEstimate.residual: the statics' misfit [N]
)
WHEEL_COLUMNS = ("steer_torque", "steer_angle", "wheel_speed", "cmd_steer", "cmd_wheel_speed")


@dataclass
class SimLog:
    """Time series of a run, as numpy arrays (one row per control tick)."""

    t: np.ndarray
    pose: np.ndarray            #: (N, 3) x, y, yaw [m, m, rad]
    twist: np.ndarray           #: (N, 3) true vx, vy, wz, robot frame
    wrench_true: np.ndarray     #: (N, 3) fx, fy, tz applied, at P, robot frame
    wrench_est: np.ndarray      #: (N, 3) Controller's F'_APP, T'_APP
    mode: np.ndarray            #: (N,) 1, 2, 3
    cmd_twist: np.ndarray       #: (N, 3)
    user_twist: np.ndarray      #: (N, 3)
    odometry: np.ndarray        #: (N, 3)
    status: np.ndarray          #: (N,) Controller status bits
    faults: np.ndarray          #: (N,) Controller fault bits
    collision: np.ndarray       #: (N,) bool: a robot geom touches an obstacle
    steer_torque: np.ndarray    #: (N, 4) as sensed (noise, bias) [N m]
    steer_angle: np.ndarray     #: (N, 4) [rad]
    wheel_speed: np.ndarray     #: (N, 4) [rad/s]
    cmd_steer: np.ndarray       #: (N, 4)
    cmd_wheel_speed: np.ndarray  #: (N, 4)
    scan_t: np.ndarray          #: (M,) times of the laser scans
    scans: np.ndarray | None    #: (M, beams) ranges, if kept
    clearance: np.ndarray       #: (M,) robot-obstacle distance at each scan time (inf: no obstacles)
    shared: np.ndarray | None = None  #: (N,) SharedControl's SHARED_* flags
    goal: np.ndarray | None = None    #: (N, 2) PushIntent's goal rho [m], gamma [rad] (nan: none)
    #: (N,) uint8 AXIS_FX | AXIS_FY | AXIS_TZ bits: the estimate's components reported observable
    observable: np.ndarray | None = None
    #: (N, 3) Command.wrench: the wrench the tick acted on (the estimate, or the last consistent
    #: one while the wheels are not kinematically consistent; the true one with wrench_source
    #: "truth")
    wrench_used: np.ndarray | None = None
    #: (N, 4) Command.goal in the odometry frame: goal_x, goal_y [m], heading [rad] (the
    #: intent's), active (1/0); nan where the Command does not carry them (cores before issue
    #: 12): see :meth:`goal_world`
    goal_odom: np.ndarray | None = None
    #: (N, 3) Command.pose: x, y [m], yaw [rad] of P in the odometry frame (nan: none)
    odom_pose: np.ndarray | None = None
    #: (N,) WrenchEstimate.residual: rms of the rolling forces no wrench explains [N], what the
    #: monitor's torque-sensor check (kFaultSteerTorqueResidual) watches
    residual: np.ndarray | None = None
    #: (M, n, n) uint8 the controller's occupancy grid right after each scan's on_scan hook
    #: ([iy, ix], 0 unknown, 1 free, 2 occupied; see meta["map"]), if kept
    maps: np.ndarray | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def goal_world(self) -> np.ndarray:
        """(N, 3) the push goal in the world: x, y [m] and the intent's heading [rad]; nan
        where there is none (see :func:`goal_world`)."""
        return goal_world(self.pose, self.goal, self.goal_odom, self.odom_pose)

    def as_dict(self) -> dict[str, np.ndarray]:
        out = {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}
        return out

    def save_npz(self, path) -> None:
        np.savez_compressed(path, **self.as_dict())

    def __len__(self) -> int:
        return len(self.t)



def goal_world(pose: np.ndarray, goal: np.ndarray | None, goal_odom: np.ndarray | None = None,
               odom_pose: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) the push goal in the world: x, y [m] and the intent's heading [rad]; nan where
    there is none. From Command.goal in the odometry frame (``goal_odom``: goal_x, goal_y,
    heading, active) and Command.pose (``odom_pose``) when logged: the odometry frame is placed
    on the world by matching the first logged odometry pose to the true ``pose`` at that tick
    (whatever origin the core's odometry starts from; the odometry's own drift is then what
    the figure shows). Without them (a core before issue 12), from the robot-frame goal
    ``goal`` (rho, gamma) and the true pose: x + rho cos(yaw + gamma), y + rho sin(yaw +
    gamma), heading yaw + gamma."""
    pose = np.asarray(pose, dtype=float)
    n = len(pose)
    out = np.full((n, 3), np.nan)
    go = None if goal_odom is None else np.asarray(goal_odom, dtype=float)
    od = None if odom_pose is None else np.asarray(odom_pose, dtype=float)
    if go is not None and od is not None and len(go) == n and len(od) == n and \
            np.isfinite(go[:, 0]).any() and np.isfinite(od[:, 0]).any():
        k = int(np.flatnonzero(np.isfinite(od[:, 0]))[0])
        dyaw = pose[k, 2] - od[k, 2]
        c, s = math.cos(dyaw), math.sin(dyaw)
        tx = pose[k, 0] - (c * od[k, 0] - s * od[k, 1])
        ty = pose[k, 1] - (s * od[k, 0] + c * od[k, 1])
        active = np.isfinite(go[:, 0]) & (np.nan_to_num(go[:, 3]) > 0.5)
        out[active, 0] = tx + c * go[active, 0] - s * go[active, 1]
        out[active, 1] = ty + s * go[active, 0] + c * go[active, 1]
        out[active, 2] = go[active, 2] + dyaw
        return out
    if goal is not None and len(goal) == n:
        goal = np.asarray(goal, dtype=float)
        rho, gamma = goal[:, 0], goal[:, 1]
        ok = np.isfinite(rho) & np.isfinite(gamma) & (rho != 0.0)  # 0: no push, no goal
        a = pose[ok, 2] + gamma[ok]
        out[ok, 0] = pose[ok, 0] + rho[ok] * np.cos(a)
        out[ok, 1] = pose[ok, 1] + rho[ok] * np.sin(a)
        out[ok, 2] = a
    return out

