"""The topic contract, one owner: topics, message types, rates, QoS, frames, joint names and the
diagnostics, as the live ROS graph (:mod:`forceguide.ros`), the simulator's bags
(:mod:`forceguide.bag`), their replay and the docs (docs/ros.md, docs/bags.md, tested against
this module) use them. Plain Python: it imports anywhere, without rclpy or rosbags.

Topic names are relative (``joint_states``): the live graph's nodes resolve them under their
namespace; a bag records them absolute (``/joint_states``, :attr:`Topic.path`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

__all__ = [
    "STEER_JOINTS", "WHEEL_JOINTS", "JOINT_NAMES", "NOT_MEASURED", "ROBOT_FRAME", "LASER_FRAME",
    "ODOM_FRAME", "Topic", "TOPICS", "BAG_TOPICS", "LIVE_ONLY_TOPICS", "SENSOR_DEPTH",
    "RELIABLE_DEPTH", "DIAGNOSTIC_NAME", "HARDWARE_ID", "DIAGNOSTIC_OK", "DIAGNOSTIC_WARN",
    "DIAGNOSTIC_ERROR", "diagnostic_summary", "live_type", "topic",
]

#: JointState names in the wheel order 0 front-left, 1 rear-left, 2 rear-right, 3 front-right:
#: ``steer_i`` position = steering angle [rad], effort = steering torque [N m]; ``wheel_i``
#: velocity = wheel speed [rad/s].
STEER_JOINTS = tuple(f"steer_{i}" for i in range(4))
WHEEL_JOINTS = tuple(f"wheel_{i}" for i in range(4))
JOINT_NAMES = STEER_JOINTS + WHEEL_JOINTS
#: What a JointState carries where nothing is measured or commanded (a steering rate, a wheel's
#: angle or torque): not a made-up 0.
NOT_MEASURED = math.nan

#: Frames of the bags, and the live graph's defaults (``ros.base_frame``, ``ros.odom_frame``).
ROBOT_FRAME, LASER_FRAME, ODOM_FRAME = "base_link", "laser", "odom"

#: Queue depths: a subscription to sensor data is best effort (it takes reliable and
#: best-effort publishers alike, as drivers use both) and deeper than the sensor-data profile's
#: 5, to ride out a burst at 1 kHz; everything else is reliable.
SENSOR_DEPTH = 50
RELIABLE_DEPTH = 10


@dataclass(frozen=True)
class Topic:
    name: str               #: relative: resolved under the graph's namespace
    type: str               #: ROS 2 message type, package/msg/Name
    bag: str | None         #: its rate in a simulator bag; None: not in bags
    live: str | None        #: who publishes it live: "robot" (the graph subscribes), "graph",
                            #: "bridge" (the MuJoCo bridge), or None: bags only
    qos: str = "reliable"   #: "sensor" (best effort, SENSOR_DEPTH), "reliable" or "latched"
                            #: (transient local, a late subscriber gets the last message)

    @property
    def path(self) -> str:
        return "/" + self.name


#: Every topic, in the order docs/bags.md lists them.
TOPICS: tuple[Topic, ...] = (
    Topic("tf_static", "tf2_msgs/msg/TFMessage", "once, at the start", None, "latched"),
    Topic("scan", "sensor_msgs/msg/LaserScan", "every scan", "robot", "sensor"),
    Topic("local_costmap", "nav_msgs/msg/OccupancyGrid", "every scan, with shared control", "graph",
          "latched"),
    Topic("joint_states", "sensor_msgs/msg/JointState", "every tick", "robot", "sensor"),
    Topic("cmd_vel", "geometry_msgs/msg/Twist", "every tick", "graph"),
    Topic("user_cmd_vel", "geometry_msgs/msg/Twist", "every tick", "graph"),
    Topic("applied_wrench", "geometry_msgs/msg/WrenchStamped", "every tick", "graph"),
    Topic("ground_truth_wrench", "geometry_msgs/msg/WrenchStamped", "every tick", "bridge"),
    Topic("mode", "std_msgs/msg/UInt8", "every tick", "graph"),
    Topic("wheel_commands", "sensor_msgs/msg/JointState", "every tick", "graph"),
    Topic("push_goal", "geometry_msgs/msg/PoseStamped", "50 Hz", "graph"),
    Topic("push_path", "nav_msgs/msg/Path", "50 Hz", "graph"),
    Topic("odom", "nav_msgs/msg/Odometry", "100 Hz", "graph"),
    Topic("ground_truth_odom", "nav_msgs/msg/Odometry", "100 Hz", "bridge"),
    Topic("tf", "tf2_msgs/msg/TFMessage", "100 Hz", None),
    Topic("diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "10 Hz", "graph"),
    # header.stamp: the joint state before which the graph applied the scan stamped time_ref
    Topic("scan_applied", "sensor_msgs/msg/TimeReference", None, "graph"),
)
_BY_NAME = {t.name: t for t in TOPICS}

#: "/topic" -> (message type, rate) of a simulator bag.
BAG_TOPICS: Mapping[str, tuple[str, str]] = {t.path: (t.type, t.bag) for t in TOPICS if t.bag}
#: Topics only the live graph publishes (``forceguide ros record`` takes them too).
LIVE_ONLY_TOPICS: Mapping[str, tuple[str, str]] = {
    t.path: (t.type, "every scan the graph applies") for t in TOPICS if t.bag is None}


def live_type(name: str, *, cmd_vel_stamped: bool = False) -> str:
    """The message type of topic ``name`` on the live graph: the contract's, but /cmd_vel is a
    geometry_msgs/TwistStamped with ``ros.cmd_vel_stamped``."""
    if name == "cmd_vel" and cmd_vel_stamped:
        return "geometry_msgs/msg/TwistStamped"
    return topic(name).type


def topic(name: str) -> Topic:
    """The contract's topic ``name`` (relative, e.g. "joint_states"); KeyError naming it if the
    contract has none."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise KeyError(f"no topic {name!r} in the contract (forceguide.contract.TOPICS)") from None


#: The one DiagnosticStatus the graph publishes, and a bag logs, is named this.
DIAGNOSTIC_NAME = "forceguide: controller"
HARDWARE_ID = "azimut3"
DIAGNOSTIC_OK, DIAGNOSTIC_WARN, DIAGNOSTIC_ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus


def diagnostic_summary(faults: int, status: int, shared: int = 0, scan_age: float = math.inf, *,
                       shared_control: bool = True, scan_timeout: float = 0.5,
                       mode: int | None = None) -> tuple[int, str, list[tuple[str, str]]]:
    """The controller's health as (level, message, [(key, value)]) for a
    ``diagnostic_msgs/DiagnosticStatus``: level 0 OK, 1 WARN, 2 ERROR.

    ``faults``, ``status``, ``shared``: the Command's FAULT_*, STATUS_* and SHARED_* bits (a
    publisher at a few Hz should pass the faults and shared flags OR-ed over its period, so
    that a one-tick event is not lost, and the latest status); ``scan_age``: seconds since the
    last laser scan (inf: none yet); ``shared_control``: whether the controller runs shared
    control (without it the scan does not matter); ``scan_timeout``: the controller's
    ``shared_control.scan_timeout`` [s].

    ERROR: any fault (a non-finite input or dt: the controller stops the platform). WARN:
    shared control stopped the platform (no admissible motion), or its scan is stale or
    missing (forward motion stopped). OK otherwise; the message then says what holds the
    motion, if anything (speed limited by obstacles, wheels aligning, speed limit, standstill).
    """
    from forceguide import _core as c
    from forceguide.flags import SHARED_NAMES, STATUS_NAMES, names_of

    faults, status, shared = int(faults), int(status), int(shared)
    scan_age = float(scan_age)
    values = [("faults", ", ".join(names_of(faults)) or "none"),
              ("status", ", ".join(names_of(status, STATUS_NAMES)) or "none"),
              ("shared_control", ("on: " + (", ".join(names_of(shared, SHARED_NAMES)) or "user twist"))
               if shared_control else "off"),
              ("scan_age", f"{scan_age:.3f} s" if math.isfinite(scan_age) else "no scan yet")]
    if mode is not None:
        values.insert(0, ("mode", str(int(mode))))
    if faults == c.FAULT_LASER:
        return (DIAGNOSTIC_ERROR, "fault (laser): the scan was rejected or erased obstacles seen a "
                f"moment ago; shared control stops once the last trusted one is {scan_timeout:g} s old",
                values)
    if faults:
        bad = ", ".join(names_of(faults)) or f"0x{faults:x}"
        return DIAGNOSTIC_ERROR, f"fault ({bad}): the controller stops the platform", values
    warnings = []
    if shared_control:
        if shared & c.SHARED_BLOCKED:
            warnings.append("no admissible motion: stopped by shared control")
        if not math.isfinite(scan_age):
            warnings.append("no laser scan yet: forward motion stopped")
        elif shared & c.SHARED_STALE_SCAN or scan_age > scan_timeout:
            warnings.append(f"laser scan stale ({scan_age:.2f} s old, timeout {scan_timeout:g} s): "
                            "forward motion stopped")
    if warnings:
        return DIAGNOSTIC_WARN, "; ".join(warnings), values
    notes = []
    if shared_control and shared & c.SHARED_LIMITED:
        notes.append("speed limited by obstacles")
    for bit, text in ((c.STATUS_ALIGNING, "wheels aligning"), (c.STATUS_SATURATED, "at the speed limit"),
                      (c.STATUS_STANDSTILL, "standstill")):
        if status & bit:
            notes.append(text)
    return DIAGNOSTIC_OK, "ok" + (": " + ", ".join(notes) if notes else ""), values
