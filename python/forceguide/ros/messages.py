"""Between ROS 2 messages and the core's values: no computation beyond unit-free copying.

Joint names of the topic contract: ``steer_0..3`` (position = steering angle [rad], effort =
steering torque [N m]) and ``wheel_0..3`` (velocity = wheel speed [rad/s]), wheels in the order
0 front-left, 1 rear-left, 2 rear-right, 3 front-right, in any order within a message.
"""
from __future__ import annotations

import math
from typing import Sequence

from forceguide.contract import NOT_MEASURED, STEER_JOINTS, WHEEL_JOINTS

__all__ = ["STEER_JOINTS", "WHEEL_JOINTS", "JointIndex", "JointStateError", "stamp_ns",
           "set_stamp", "fill_twist", "fill_wrench", "fill_goal", "fill_path", "fill_costmap",
           "fill_wheel_commands", "ranges_of"]



class JointStateError(ValueError):
    """A JointState that does not carry the four wheels' states."""


class JointIndex:
    """Where each value of the contract sits in JointStates named ``names`` (cached per name
    list, as a driver sends the same one every time)."""

    def __init__(self, names: Sequence[str]):
        names = list(names)
        position = {n: i for i, n in enumerate(names)}
        repeated = sorted({n for n in names if names.count(n) > 1} & set(STEER_JOINTS + WHEEL_JOINTS))
        if repeated:  # which value is the joint's? none: the message is ambiguous
            raise JointStateError(f"joint_states names joint(s) {', '.join(repeated)} more than once")
        missing = [j for j in STEER_JOINTS + WHEEL_JOINTS if j not in position]
        if missing:
            raise JointStateError(f"joint_states lacks joint(s) {', '.join(missing)} "
                                  f"(has {', '.join(names) or 'none'})")
        self.names = tuple(names)
        self.steer = [position[j] for j in STEER_JOINTS]
        self.wheel = [position[j] for j in WHEEL_JOINTS]
        self.need = max(self.steer) + 1, max(self.wheel) + 1

    def read(self, msg) -> tuple[list[float], list[float], list[float]]:
        """(steer_torque, steer_angle, wheel_speed) of a JointState with these names."""
        pos, vel, eff = msg.position, msg.velocity, msg.effort
        need_steer, need_wheel = self.need
        if len(pos) < need_steer or len(eff) < need_steer or len(vel) < need_wheel:
            raise JointStateError(
                f"joint_states arrays too short for their {len(self.names)} names: "
                f"position {len(pos)}, velocity {len(vel)}, effort {len(eff)}")
        return ([eff[i] for i in self.steer], [pos[i] for i in self.steer],
                [vel[i] for i in self.wheel])


def stamp_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def set_stamp(header, ns: int, frame_id: str) -> None:
    header.stamp.sec, header.stamp.nanosec = divmod(int(ns), 1_000_000_000)
    header.frame_id = frame_id


def fill_twist(msg, twist) -> None:
    msg.linear.x, msg.linear.y, msg.angular.z = twist.vx, twist.vy, twist.wz


def fill_wrench(msg, wrench) -> None:
    w = msg.wrench
    w.force.x, w.force.y, w.torque.z = wrench.fx, wrench.fy, wrench.tz


def _yaw_quaternion(q, yaw: float) -> None:
    q.x, q.y, q.z, q.w = 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def fill_odometry(msg, ns: int, odom_frame: str, base_frame: str, pose, twist) -> None:
    """nav_msgs/Odometry of a planar pose (x, y, yaw) in ``odom_frame`` and a twist (vx, vy, wz)
    in ``base_frame`` (REP-105); covariances left zero (none is estimated)."""
    set_stamp(msg.header, ns, odom_frame)
    msg.child_frame_id = base_frame
    x, y, yaw = pose
    p = msg.pose.pose
    p.position.x, p.position.y = float(x), float(y)
    _yaw_quaternion(p.orientation, float(yaw))
    vx, vy, wz = twist
    t = msg.twist.twist
    t.linear.x, t.linear.y, t.angular.z = float(vx), float(vy), float(wz)


def fill_goal(msg, goal) -> None:
    """PoseStamped of the push goal g: at (rho cos gamma, rho sin gamma), facing gamma."""
    p = msg.pose
    p.position.x, p.position.y = goal.point.x, goal.point.y
    _yaw_quaternion(p.orientation, goal.gamma)


def fill_path(msg, goal, pose_type) -> None:
    """nav_msgs/Path of the arc of path points to the goal (PushIntent's, eq. 4.20)."""
    poses = []
    for x, y in goal.path.tolist():
        pose = pose_type()
        pose.header = msg.header
        pose.pose.position.x, pose.pose.position.y = x, y
        pose.pose.orientation.w = 1.0
        poses.append(pose)
    msg.poses = poses


#: OccupancyGrid values of the core's CellState: unknown -1, free 0, occupied 100.
_COSTMAP_VALUES = (-1, 0, 100)


def fill_costmap(msg, occupancy_map) -> None:
    """nav_msgs/OccupancyGrid of the local map, placed in base_link now (the grid is held in the
    robot frame of the last scan; the odometry since then places it)."""
    import numpy as np

    grid = occupancy_map.grid
    n = int(occupancy_map.cells_per_side)
    res = float(occupancy_map.params.resolution)
    c, s, tx, ty = occupancy_map.scan_frame  # robot now -> robot at the scan
    o = float(occupancy_map.origin)
    # the grid corner (o, o) of the scan frame, in the current robot frame: R^T (p - t)
    dx, dy = o - tx, o - ty
    info = msg.info
    info.resolution = res
    info.width = info.height = n
    info.origin.position.x, info.origin.position.y = c * dx + s * dy, -s * dx + c * dy
    _yaw_quaternion(info.origin.orientation, -math.atan2(s, c))
    msg.data = np.asarray(_COSTMAP_VALUES, dtype=np.int8)[grid].ravel().tolist()


def fill_wheel_commands(msg, wheels) -> None:
    """JointState of the set points: steer_i position, wheel_i velocity (the rest is not
    commanded: NaN, as in the bags)."""
    steer = wheels.steer_angle.tolist()
    speed = wheels.wheel_speed.tolist()
    msg.position = steer + [NOT_MEASURED] * 4
    msg.velocity = [NOT_MEASURED] * 4 + speed


def ranges_of(msg) -> tuple:
    """(ranges, angle_min, angle_max, angle_increment) of a LaserScan, as update_scan takes."""
    import numpy as np

    ranges = np.frombuffer(msg.ranges, dtype=np.float32).astype(np.float64) \
        if isinstance(msg.ranges, memoryview) or hasattr(msg.ranges, "typecode") \
        else np.asarray(msg.ranges, dtype=np.float64)
    return ranges, msg.angle_min, msg.angle_max, msg.angle_increment
