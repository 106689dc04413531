"""The thesis's ROS graph (annex B, fig. B.2) as five rclpy nodes around the core's Controller.

=====================  ===========================================  ==============================
node                   stage of the core (its config sections)      topics
=====================  ===========================================  ==============================
user_force_control     WrenchEstimator, ModeSelector,               in /joint_states; out
                       MotionAssistance, PushIntent                 /user_cmd_vel, /applied_wrench,
                                                                    /mode, /push_goal, /push_path
local_avoidance        OccupancyMap, LocalPlanner                   in /scan; out /local_costmap
shared_control         SharedControl                                out /cmd_vel
walker_supervisor      Supervisor, the watchdog                     out /diagnostics
twist_to_icr           Kinematics                                   out /wheel_commands
=====================  ===========================================  ==============================

They run composed, on one executor in one process, and chained in memory as ros2_control chains
its controllers: one /joint_states message runs one tick of the core's ``Controller``, which is
the five stages in order, and each node publishes its own stage's result. The stages share
state within a tick (the supervisor's wheel alignment holds MotionAssistance's velocity, the last
safe twist decides the standstill of the next tick), so chaining them through DDS would delay
that feedback by a message and make a live run differ from its offline replay; in memory, a bag
of the inputs replays to the very outputs the robot saw (``forceguide replay --bag``).

Nothing here computes: messages are copied into the core's Frame and out of its Command. The
only decisions are the ROS-side safety rules of the walker_supervisor's watchdog:

* /joint_states older than ``ros.joint_states_timeout`` (0.1 s): a zero /cmd_vel (and zero wheel
  speeds, the steering held) every watchdog period, and a diagnostics ERROR. When messages come
  back the Controller restarts from rest (``reset``), as after a power-up.
* with shared control on, no /scan for ``shared_control.scan_timeout`` (0.5 s): /cmd_vel is zero
  and diagnostics ERROR, on every tick until scans return (the core itself already stops forward
  motion on a stale map; this also stops what it lets through, unseen space being unknown).
* a JointState without the contract's joints, with short arrays, or with NaN, infinite or
  non-increasing values: zero /cmd_vel, ERROR naming the problem, and the next good message
  works normally (the core's fault flags do the rest).
"""
from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from forceguide._core import FAULT_DT, SHARED_BLOCKED, SHARED_STALE_SCAN
from forceguide.config import Config
from forceguide.contract import DIAGNOSTIC_ERROR as ERROR
from forceguide.contract import DIAGNOSTIC_OK as OK
from forceguide.contract import DIAGNOSTIC_WARN as WARN
from forceguide.contract import (DIAGNOSTIC_NAME, HARDWARE_ID, NOT_MEASURED, RELIABLE_DEPTH, SENSOR_DEPTH,
                                 diagnostic_summary, topic)
from forceguide.flags import JOINT_FAULTS, LASER_FAULTS

from .messages import (JointIndex, JointStateError, fill_costmap, fill_goal, fill_odometry, fill_path,
                       fill_twist, fill_wheel_commands, fill_wrench, ranges_of, set_stamp,
                       stamp_ns, STEER_JOINTS, WHEEL_JOINTS)
from .params import NODE_SECTIONS, LiveParameters, declare_sections, gather_config

__all__ = ["ForceGuidanceGraph", "NODE_NAMES", "LatencyRecorder"]

NODE_NAMES = ("user_force_control", "local_avoidance", "shared_control", "walker_supervisor",
              "twist_to_icr")


class LatencyRecorder:
    """The last ``size`` latencies [s] (at 1 kHz, the last ~4 s: the steady state, not the
    start-up)."""

    def __init__(self, size: int = 4096):
        self.samples = np.zeros(size)
        self.count = 0

    def add(self, seconds: float) -> None:
        self.samples[self.count % len(self.samples)] = seconds
        self.count += 1

    def stats(self) -> dict[str, float]:
        n = min(self.count, len(self.samples))
        if n == 0:
            return {"samples": 0}
        s = self.samples[:n]
        return {"samples": int(self.count), "median_ms": float(np.median(s) * 1e3),
                "p99_ms": float(np.percentile(s, 99) * 1e3), "max_ms": float(s.max() * 1e3)}


def _stage_node(name: str, context, config: Config):
    from rclpy.node import Node

    node = Node(name, context=context, namespace=config.ros.namespace or None)
    declare_sections(node, NODE_SECTIONS[name], config, settable_live=True)  # LiveParameters sets them
    return node


class ForceGuidanceGraph:
    """The five annex-B nodes (``nodes``) around one Controller; add them to an executor."""

    def __init__(self, context, config: Config):
        import forceguide as fg
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import PoseStamped, Twist, TwistStamped, WrenchStamped
        from nav_msgs.msg import OccupancyGrid, Odometry, Path
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState, LaserScan, TimeReference
        from std_msgs.msg import UInt8

        nodes = {name: _stage_node(name, context, config) for name in NODE_NAMES}
        ufc, avoidance, shared, supervisor, to_icr = nodes.values()
        # executor order: a scan and a joint state ready together -> the scan first (it was
        # taken before: a driver stamps the scan at its start), as in the replay of a bag
        self.nodes = [avoidance, ufc, shared, supervisor, to_icr]
        self.supervisor_node = supervisor
        self.config = gather_config(self.nodes)  # the parameters as ROS resolved them
        self.controller = fg.Controller(self.config)
        # the stamped-input policy (scan slots, dt, silences, stray stamps): the core's, which a
        # bag's replay runs too
        self.driver = fg.EventDriver(self.controller, self.config)
        self.frame = fg.Frame()
        self.live = LiveParameters(self.config, self.controller)  # `ros2 param set` (params.py)
        for node in self.nodes:
            node.add_on_set_parameters_callback(self.live.on_set)
        ros = self.config.ros
        self.base_frame, self.odom_frame = ros.base_frame, ros.odom_frame
        self.shared_enabled = bool(self.config.shared_control.enabled)
        self.joint_timeout = float(ros.joint_states_timeout)
        self.scan_timeout = float(self.config.shared_control.scan_timeout)
        self._telemetry_ns = 0 if ros.telemetry_rate_hz == 0 else int(1e9 / ros.telemetry_rate_hz)
        self._goal_ns = int(1e9 / ros.goal_rate_hz)
        self._PoseStamped = PoseStamped

        # names, QoS: forceguide.contract's (relative names: under the nodes' namespace)
        qos = {"reliable": QoSProfile(depth=RELIABLE_DEPTH),
               "latched": QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
               "sensor": QoSProfile(depth=SENSOR_DEPTH, reliability=ReliabilityPolicy.BEST_EFFORT)}

        def publisher(node, kind, name):
            t = topic(name)
            return node.create_publisher(kind, t.name, qos[t.qos])

        self.pub_user = publisher(ufc, Twist, "user_cmd_vel")
        self.pub_wrench = publisher(ufc, WrenchStamped, "applied_wrench")
        self.pub_mode = publisher(ufc, UInt8, "mode")
        self.pub_goal = publisher(ufc, PoseStamped, "push_goal")
        self.pub_path = publisher(ufc, Path, "push_path")
        self.pub_costmap = publisher(avoidance, OccupancyGrid, "local_costmap")  # a late RViz sees it
        self.pub_applied = publisher(avoidance, TimeReference, "scan_applied")
        # /cmd_vel: Twist, or TwistStamped (ros.cmd_vel_stamped) as ros2_control's drive
        # controllers take it since Jazzy, stamped with the joint state it answers
        self.cmd_stamped = bool(ros.cmd_vel_stamped)
        self.msg_cmd_stamped = TwistStamped()
        self.pub_cmd = publisher(shared, TwistStamped if self.cmd_stamped else Twist, "cmd_vel")
        self.pub_diag = publisher(supervisor, DiagnosticArray, "diagnostics")
        self.pub_wheels = publisher(to_icr, JointState, "wheel_commands")
        self.pub_odom = publisher(to_icr, Odometry, "odom")  # the wheels' odometry
        for node, kind, name, callback in ((ufc, JointState, "joint_states", self.on_joint_states),
                                           (avoidance, LaserScan, "scan", self.on_scan)):
            t = topic(name)
            node.create_subscription(kind, t.name, callback, qos[t.qos])
        supervisor.create_timer(1.0 / ros.watchdog_rate_hz, self.watchdog)
        supervisor.create_timer(1.0 / ros.diagnostics_rate_hz, self.publish_diagnostics)
        avoidance.create_timer(1.0 / ros.costmap_rate_hz, self.publish_costmap)

        # messages, filled in place
        self.msg_cmd, self.msg_user, self.msg_zero = Twist(), Twist(), Twist()
        self.msg_wrench, self.msg_mode = WrenchStamped(), UInt8()
        self.msg_goal, self.msg_path = PoseStamped(), Path()
        self.msg_wheels, self.msg_odom = JointState(), Odometry()
        self.msg_wheels.name = list(STEER_JOINTS + WHEEL_JOINTS)
        self.msg_costmap = OccupancyGrid()
        self.msg_applied = TimeReference(source="scan")
        self._DiagnosticArray = DiagnosticArray

        self.latency = LatencyRecorder()
        self.stamp_delay = LatencyRecorder()
        self.index: JointIndex | None = None
        self.last_stamp: int | None = None  # of the last joint state stepped in line
        self.last_joint_wall: float | None = None  # any /joint_states (for the watchdog)
        self.last_good_wall: float | None = None   # one the Controller could step on
        self.last_scan_wall: float | None = None
        self.scan_invalid = math.nan  # fraction of the last scan's beams that were invalid
        self._last_telemetry = self._last_goal = -(1 << 62)
        self.ticks = 0
        self.problem: str | None = "waiting for /joint_states"
        self.level = ERROR
        self._published_kind: tuple[int, str] | None = None

    # ------------------------------------------------------------------------- inputs

    def on_scan(self, msg) -> None:
        """Queue the scan in the driver, which hands it over at the tick its slot says
        (ros.scan_delay after its stamp, whatever DDS's arrival order)."""
        stamp = stamp_ns(msg.header.stamp) or time.time_ns()
        self.driver.push_scan(stamp, self.driver.slot(stamp), *ranges_of(msg))

    def _scans_applied(self, stamp: int) -> None:
        # /scan_applied says where each scan went, so that a replay of a bag matches even a
        # scan that DDS delivered late
        for applied in self.driver.applied:
            stats = applied.stats
            self.scan_invalid = stats.invalid / max(1, stats.beams)
            if not stats.suspect:  # a trusted scan (the core's rule)
                self.last_scan_wall = time.monotonic()
            m = self.msg_applied
            set_stamp(m.header, stamp, self.base_frame)
            m.time_ref.sec, m.time_ref.nanosec = divmod(applied.stamp, 1_000_000_000)
            self.pub_applied.publish(m)

    def on_joint_states(self, msg) -> None:
        t_in = time.perf_counter()
        now = time.monotonic()
        try:
            if self.index is None or tuple(msg.name) != self.index.names:
                self.index = JointIndex(msg.name)
            torque, angle, speed = self.index.read(msg)
        except JointStateError as exc:
            self.index = None
            self.last_joint_wall = now  # the driver talks: the fault is its message, not silence
            self._stop(str(exc), msg.header.stamp)
            return
        stamp = stamp_ns(msg.header.stamp) or time.time_ns()  # a driver without stamps
        gap = math.inf if self.last_good_wall is None else now - self.last_good_wall
        self.last_joint_wall = self.last_good_wall = now
        if self.live.apply():  # parameters set since the last tick: the laser rule follows them
            self.config = config = self.live.config
            self.shared_enabled, self.scan_timeout = config.shared_control.enabled, config.shared_control.scan_timeout
        frame = self.frame
        frame.steer_torque, frame.steer_angle, frame.wheel_speed = torque, angle, speed
        cmd = self.driver.joint_state(stamp, frame, gap)  # the scans due, then the step
        self._scans_applied(stamp)
        if not cmd.faults & FAULT_DT:
            self.last_stamp = stamp
        self.ticks += 1
        graph_problem = self._graph_problem(now)
        problem = graph_problem or self._fault_problem(cmd)
        # A fault is the core's to act on: its safe stop is a zero command already, and a frame
        # it merely rejects coasts on the last command (as a replay of the bag does). Only what
        # the core cannot see -- the laser's absence -- zeroes the output here.
        if graph_problem is None:
            fill_twist(self.msg_cmd, cmd.twist)
            self._publish_cmd(self.msg_cmd, stamp)
            fill_wheel_commands(self.msg_wheels, cmd.wheels)
        else:
            self._publish_cmd(self.msg_zero, stamp)
            self._hold_wheels(cmd.wheels.steer_angle)
        set_stamp(self.msg_wheels.header, stamp, self.base_frame)
        self.pub_wheels.publish(self.msg_wheels)
        self.latency.add(time.perf_counter() - t_in)
        # a wall-clock stamp (a driver's, or the latency bench's) also gives the delay from the
        # sender's publish, DDS included: meaningless with a simulated clock, reported apart
        self.stamp_delay.add((time.time_ns() - stamp) * 1e-9)
        self._telemetry(cmd, stamp)
        self._set_level(problem, cmd)

    def _fault_problem(self, cmd) -> str | None:
        """The core's fault flags, as a diagnostic (the command is the core's), or None."""
        if cmd.faults & JOINT_FAULTS:
            return "bad joint_states: " + self._summary(cmd)[1]
        if cmd.faults & LASER_FAULTS:
            return "laser: " + self._summary(cmd)[1]
        return None

    def _graph_problem(self, now: float) -> str | None:
        """Why /cmd_vel must be zero now whatever the core says, or None."""
        if self.shared_enabled:
            if self.last_scan_wall is None:
                return "no /scan yet (shared control needs the laser)"
            age = now - self.last_scan_wall
            if age > self.scan_timeout:
                return f"/scan stale: last accepted scan {age * 1e3:.0f} ms ago"
        return None

    def _hold_wheels(self, steer) -> None:
        self.msg_wheels.position = list(steer) + [NOT_MEASURED] * 4
        self.msg_wheels.velocity = [NOT_MEASURED] * 4 + [0.0] * 4

    def _publish_cmd(self, twist, stamp: int | None) -> None:
        """/cmd_vel, a Twist or (ros.cmd_vel_stamped) a TwistStamped stamped ``stamp`` [ns]
        (None: now, for the watchdog's stop) in base_frame."""
        if not self.cmd_stamped:
            self.pub_cmd.publish(twist)
            return
        m = self.msg_cmd_stamped
        if stamp is None:
            m.header.stamp = self.supervisor_node.get_clock().now().to_msg()
            m.header.frame_id = self.base_frame
        else:
            set_stamp(m.header, stamp, self.base_frame)
        m.twist = twist
        self.pub_cmd.publish(m)

    def _stop(self, problem: str, stamp) -> None:
        self._publish_cmd(self.msg_zero, stamp_ns(stamp))
        self._hold_wheels(self.controller.last.wheels.steer_angle)
        self.msg_wheels.header.stamp = stamp
        self.pub_wheels.publish(self.msg_wheels)
        self._set_level(problem, None)

    # ------------------------------------------------------------------------ outputs

    def _telemetry(self, cmd, stamp: int) -> None:
        if stamp - self._last_telemetry >= self._telemetry_ns:
            self._last_telemetry = stamp
            fill_twist(self.msg_user, cmd.user_twist)
            self.pub_user.publish(self.msg_user)
            set_stamp(self.msg_wrench.header, stamp, self.base_frame)
            fill_wrench(self.msg_wrench, cmd.estimate.wrench)
            self.pub_wrench.publish(self.msg_wrench)
            self.msg_mode.data = int(cmd.mode)
            self.pub_mode.publish(self.msg_mode)
            pose, odometry = cmd.pose, cmd.odometry  # the core's: integrated from the wheels
            fill_odometry(self.msg_odom, stamp, self.odom_frame, self.base_frame,
                          (pose.x, pose.y, pose.yaw), (odometry.vx, odometry.vy, odometry.wz))
            self.pub_odom.publish(self.msg_odom)
        if stamp - self._last_goal >= self._goal_ns:
            self._last_goal = stamp
            set_stamp(self.msg_goal.header, stamp, self.base_frame)
            fill_goal(self.msg_goal, cmd.goal)
            self.pub_goal.publish(self.msg_goal)
            set_stamp(self.msg_path.header, stamp, self.base_frame)
            fill_path(self.msg_path, cmd.goal, self._PoseStamped)
            self.pub_path.publish(self.msg_path)

    def publish_costmap(self) -> None:
        if self.last_stamp is None:
            return
        set_stamp(self.msg_costmap.header, self.last_stamp, self.base_frame)
        fill_costmap(self.msg_costmap, self.controller.occupancy_map)
        self.pub_costmap.publish(self.msg_costmap)

    def watchdog(self) -> None:
        if self.last_joint_wall is None:
            return
        age = time.monotonic() - self.last_joint_wall
        if age > self.joint_timeout:
            self._publish_cmd(self.msg_zero, None)
            self._hold_wheels(self.controller.last.wheels.steer_angle)
            self.pub_wheels.publish(self.msg_wheels)
            self._set_level(f"/joint_states stale: none for {age * 1e3:.0f} ms", None)

    def _set_level(self, problem: str | None, cmd) -> None:
        """Note the health of this tick; report at once when its kind changes."""
        blocked = cmd is not None and bool(cmd.shared & _BLOCKED)
        self.level = ERROR if problem is not None else WARN if blocked else OK
        self.problem = problem
        if self._kind() != self._published_kind:
            self.publish_diagnostics()

    def _kind(self) -> tuple:
        # the changing figures after a colon ("none for 123 ms") are not a new kind
        return self.level, None if self.problem is None else self.problem.split(":")[0]

    def _summary(self, cmd) -> tuple[int, str, list[tuple[str, str]]]:
        return diagnostic_summary(cmd.faults, cmd.status, cmd.shared, cmd.scan_age,
                                  shared_control=self.shared_enabled,
                                  scan_timeout=self.scan_timeout, mode=int(cmd.mode))

    def diagnostics(self) -> dict[str, Any]:
        """The walker_supervisor's report: level, message and key values -- the core's health
        (forceguide.bag.diagnostic_summary, as the simulator's bags log it) and the graph's."""
        level, message, pairs = self._summary(self.controller.last)
        if self.problem is not None:
            level, message = ERROR, self.problem
        now = time.monotonic()
        values = dict(pairs)
        values.update({"shared_control_enabled": self.shared_enabled,
                       "joint_states_age_ms": _age_ms(self.last_joint_wall, now),
                       "scan_age_ms": _age_ms(self.last_scan_wall, now),
                       "scan_invalid_fraction": self.scan_invalid, "ticks": self.ticks})
        values.update({f"latency_{k}": v for k, v in self.latency.stats().items()})
        values.update({f"stamp_to_cmd_vel_{k}": v for k, v in self.stamp_delay.stats().items()})
        return {"level": level, "message": message, "values": values}

    def publish_diagnostics(self) -> None:
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

        report = self.diagnostics()
        status = DiagnosticStatus(level=bytes([report["level"]]), name=DIAGNOSTIC_NAME,
                                  message=report["message"], hardware_id=HARDWARE_ID)
        status.values = [KeyValue(key=k, value=_text(v)) for k, v in report["values"].items()]
        array = self._DiagnosticArray()
        array.header.stamp = self.supervisor_node.get_clock().now().to_msg()
        array.status = [status]
        self.pub_diag.publish(array)
        self._published_kind = self._kind()

    def destroy(self) -> None:
        for node in self.nodes:
            node.destroy_node()


def _age_ms(then: float | None, now: float) -> float:
    return math.inf if then is None else (now - then) * 1e3


def _text(value: Any) -> str:
    return f"{value:.3f}" if isinstance(value, float) else str(value)


_BLOCKED = int(SHARED_BLOCKED) | int(SHARED_STALE_SCAN)
