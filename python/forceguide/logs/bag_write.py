"""Writing a simulator run (a SimLog) as a rosbag2 folder: MCAP, the contract's topics, exact
integer-nanosecond stamps, the run's configuration in custom_data (docs/bags.md)."""
from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from forceguide.contract import (DIAGNOSTIC_NAME, JOINT_NAMES, LASER_FRAME, NOT_MEASURED,
                                 ODOM_FRAME, ROBOT_FRAME, diagnostic_summary,
                                 topic as contract_topic)
from forceguide.jsonable import jsonable
from forceguide.leftovers import temporary_beside

from .bag_common import (CUSTOM_PREFIX, DIAGNOSTICS_RATE_HZ, FORMAT_VERSION, GOAL_RATE_HZ, ODOM_RATE_HZ,
                         TOPICS, BagError, _JOINT_STATE, _LASER_SCAN, _NS, _typestore, check_bag_target,
                         config_toml, costmap_data, push_path_points)


def _stamp_ns(t: np.ndarray, dt: float) -> tuple[np.ndarray, int]:
    """Integer-nanosecond stamps of tick times t = tick * dt, and dt in ns."""
    dt_ns = round(dt * _NS)
    if dt_ns <= 0 or abs(dt * _NS - dt_ns) > 1e-6:
        raise BagError(f"the control period {dt!r} s is not a whole number of nanoseconds")
    ticks = np.rint(np.asarray(t, dtype=float) / dt).astype(np.int64)
    return ticks * dt_ns, dt_ns


def write_sim_bag(log, out_dir: str | Path, config, *, scenario: str, seed: int,
                  options: Mapping[str, Any] | None = None, compress: bool = True) -> Path:
    """Write a simulator run (a :class:`~forceguide.sim.loop.SimLog`) as a rosbag2 folder
    ``out_dir`` (MCAP; topics in the module docstring); returns its path.

    ``config``: the forceguide Config the run used (its TOML goes into custom_data, with
    ``shared_control.enabled`` as ``log.meta["shared_control_enabled"]`` says the controller
    ran); ``scenario``, ``seed``, ``options`` (JSON-able: e.g. the corridor layout) go there too.
    The laser geometry comes from ``log.meta["laser"]``, the occupancy grids from ``log.maps``
    (both written by SimLoop.run; /scan needs ``keep_scans=True``).

    Written into a temporary sibling folder and renamed into place when complete: BagError if
    ``out_dir`` exists (before any work), and a failure leaves nothing behind."""
    from forceguide.config import Config, loads_config

    target = check_bag_target(out_dir)
    if not isinstance(config, Config):
        raise BagError(f"{target}: a bag needs the run's forceguide Config, got {type(config).__name__}")
    meta = log.meta
    enabled = meta.get("shared_control_enabled")
    enabled = bool(config.shared_control.enabled) if enabled is None else bool(enabled)
    # the simulator hands each scan to the controller before the tick of its own stamp
    toml = config_toml(config, {"shared_control.enabled": enabled, "ros.scan_delay": 0.0})
    expected = config.to_dict()
    expected["shared_control"]["enabled"] = enabled
    expected["ros"]["scan_delay"] = 0.0
    if loads_config(toml).to_dict() != expected:  # cannot happen unless a value does not round-trip
        raise BagError(f"{target}: the configuration does not round-trip through TOML")
    custom = {
        "format_version": FORMAT_VERSION,
        "version": _version(),
        "scenario": str(scenario),
        "seed": str(int(seed)),
        "options": json.dumps(jsonable(options or {}), sort_keys=True),
        "config_toml": toml,
        "shared_control_enabled": "true" if enabled else "false",
        "wrench_source": str(meta.get("wrench_source", "estimate")),
        "dt": repr(float(meta["dt"])),
        "laser": json.dumps(jsonable(meta.get("laser"))),
        "joints": "steer_0..3 (position: steering angle [rad], effort: steering torque [N m]), "
                  "wheel_0..3 (velocity: wheel speed [rad/s]); 0 front-left, 1 rear-left, "
                  "2 rear-right, 3 front-right; NaN: not measured",
    }
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = temporary_beside(target, ".partial", directory=True)  # removes a killed run's
    try:
        inner = staging / target.name  # the .mcap file is named after this folder
        _write(log, inner, config, custom, compress)
        check_bag_target(target)  # appeared meanwhile?
        os.rename(inner, target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return target


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("forceguide")
    except Exception:  # noqa: BLE001 - a source checkout without metadata
        import forceguide

        return forceguide.__version__


class _Messages:
    """Builds the typestore's message objects (rosbags dataclasses) from plain values."""

    def __init__(self):
        self.ts = ts = _typestore()
        self.T = ts.types
        g = lambda name: ts.types[name]  # noqa: E731
        self.Time, self.Header = g("builtin_interfaces/msg/Time"), g("std_msgs/msg/Header")
        self.Vector3, self.Point = g("geometry_msgs/msg/Vector3"), g("geometry_msgs/msg/Point")
        self.Quaternion, self.Pose = g("geometry_msgs/msg/Quaternion"), g("geometry_msgs/msg/Pose")
        self.Twist, self.Wrench = g("geometry_msgs/msg/Twist"), g("geometry_msgs/msg/Wrench")
        self.WrenchStamped = g("geometry_msgs/msg/WrenchStamped")
        self.PoseStamped = g("geometry_msgs/msg/PoseStamped")
        self.JointState, self.LaserScan = g(_JOINT_STATE), g(_LASER_SCAN)
        self.UInt8 = g("std_msgs/msg/UInt8")
        self.Path, self.Odometry = g("nav_msgs/msg/Path"), g("nav_msgs/msg/Odometry")
        self.OccupancyGrid, self.MapMetaData = g("nav_msgs/msg/OccupancyGrid"), g("nav_msgs/msg/MapMetaData")
        self.PoseWithCovariance = g("geometry_msgs/msg/PoseWithCovariance")
        self.TwistWithCovariance = g("geometry_msgs/msg/TwistWithCovariance")
        self.TFMessage = g("tf2_msgs/msg/TFMessage")
        self.TransformStamped = g("geometry_msgs/msg/TransformStamped")
        self.Transform = g("geometry_msgs/msg/Transform")
        self.DiagnosticArray = g("diagnostic_msgs/msg/DiagnosticArray")
        self.DiagnosticStatus = g("diagnostic_msgs/msg/DiagnosticStatus")
        self.KeyValue = g("diagnostic_msgs/msg/KeyValue")
        self.zero_cov = np.zeros(36)

    def time(self, ns: int):
        return self.Time(sec=int(ns // _NS), nanosec=int(ns % _NS))

    def header(self, ns: int, frame: str):
        return self.Header(stamp=self.time(ns), frame_id=frame)

    def vector(self, x, y, z):
        return self.Vector3(x=float(x), y=float(y), z=float(z))

    def yaw_quaternion(self, yaw: float):
        return self.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))

    def planar_pose(self, x: float, y: float, yaw: float):
        return self.Pose(position=self.Point(x=float(x), y=float(y), z=0.0),
                         orientation=self.yaw_quaternion(float(yaw)))

    def twist(self, vx, vy, wz):
        return self.Twist(linear=self.vector(vx, vy, 0.0), angular=self.vector(0.0, 0.0, wz))

    def wrench(self, ns, fx, fy, tz):
        return self.WrenchStamped(header=self.header(ns, ROBOT_FRAME), wrench=self.Wrench(
            force=self.vector(fx, fy, 0.0), torque=self.vector(0.0, 0.0, tz)))

    def joints(self, ns, position, velocity, effort):
        return self.JointState(header=self.header(ns, ROBOT_FRAME), name=list(JOINT_NAMES),
                               position=position, velocity=velocity, effort=effort)

    def transform(self, ns, parent, child, x, y, z, yaw):
        return self.TransformStamped(
            header=self.header(ns, parent), child_frame_id=child,
            transform=self.Transform(translation=self.vector(x, y, z),
                                     rotation=self.yaw_quaternion(yaw)))


def _write(log, path: Path, config, custom: Mapping[str, str], compress: bool) -> None:
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

    m = _Messages()
    ts = m.ts
    meta = log.meta
    dt = float(meta["dt"])
    stamps, dt_ns = _stamp_ns(log.t, dt)
    n = len(stamps)
    if n and np.any(np.diff(stamps) <= 0):
        raise BagError(f"{path.name}: the log's tick times do not increase")
    ticks = stamps // dt_ns
    laser = meta.get("laser")
    have_scans = laser is not None and log.scans is not None and len(log.scan_t) > 0
    scan_ticks = _stamp_ns(log.scan_t, dt)[0] // dt_ns if have_scans else np.zeros(0, np.int64)
    have_maps = have_scans and log.maps is not None and meta.get("map") is not None
    spacing = float(config.push_intent.path_spacing)
    shared_on = custom["shared_control_enabled"] == "true"
    scan_timeout = float(config.shared_control.scan_timeout)
    every = {name: max(1, round(1.0 / (rate * dt)))
             for name, rate in (("goal", GOAL_RATE_HZ), ("odom", ODOM_RATE_HZ),
                                ("diagnostics", DIAGNOSTICS_RATE_HZ))}

    writer = Writer(path, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
    if compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    for key, value in custom.items():
        writer.set_custom_data(CUSTOM_PREFIX + key, value)
    latched = Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
                  QosTime(0, 0), QosTime(0, 0), QosLiveliness.SYSTEM_DEFAULT, QosTime(0, 0), False)
    writer.open()
    try:
        conn = {}
        for topic, (msgtype, _) in TOPICS.items():
            if topic == "/scan" and not have_scans or topic == "/local_costmap" and not have_maps:
                continue
            if topic == "/tf_static" and laser is None:
                continue
            conn[topic] = writer.add_connection(
                topic, msgtype, typestore=ts,
                offered_qos_profiles=[latched] if contract_topic(topic[1:]).qos == "latched" else ())
        serialize = ts.serialize_cdr

        def put(topic: str, ns: int, message) -> None:
            writer.write(conn[topic], int(ns), serialize(message, message.__msgtype__))

        nan4 = np.full(4, NOT_MEASURED)
        goal = log.goal if log.goal is not None else np.full((n, 2), np.nan)
        shared = log.shared if log.shared is not None else np.zeros(n, np.uint32)
        if laser is not None and n:
            x, y, z = laser["position"]
            put("/tf_static", stamps[0], m.TFMessage(transforms=[
                m.transform(stamps[0], ROBOT_FRAME, LASER_FRAME, x, y, z, 0.0)]))
        def odometry(ns: int, pose, twist):
            return m.Odometry(
                header=m.header(ns, ODOM_FRAME), child_frame_id=ROBOT_FRAME,
                pose=m.PoseWithCovariance(pose=m.planar_pose(*pose), covariance=m.zero_cov),
                twist=m.TwistWithCovariance(twist=m.twist(*twist), covariance=m.zero_cov))

        j = 0
        faults_or = shared_or = 0
        oldest_scan = 0.0  # the scan's largest age in the diagnostics period [s]
        last_scan_ns = None
        for k in range(n):
            ns, tick = int(stamps[k]), int(ticks[k])
            # the scans of this tick reach the controller before its step: they come first
            while j < len(scan_ticks) and scan_ticks[j] <= tick:
                scan_ns = int(scan_ticks[j] * dt_ns)
                put("/scan", scan_ns, _scan_message(m, scan_ns, log.scans[j], laser))
                if have_maps:
                    put("/local_costmap", scan_ns, _costmap_message(m, scan_ns, log.maps[j], meta["map"]))
                last_scan_ns = scan_ns
                j += 1
            put("/joint_states", ns, m.joints(
                ns, np.concatenate((log.steer_angle[k], nan4)), np.concatenate((nan4, log.wheel_speed[k])),
                np.concatenate((log.steer_torque[k], nan4))))
            put("/cmd_vel", ns, m.twist(*log.cmd_twist[k]))
            put("/user_cmd_vel", ns, m.twist(*log.user_twist[k]))
            put("/applied_wrench", ns, m.wrench(ns, *log.wrench_est[k]))
            put("/mode", ns, m.UInt8(data=int(log.mode[k])))
            put("/wheel_commands", ns, m.joints(
                ns, np.concatenate((log.cmd_steer[k], nan4)),
                np.concatenate((nan4, log.cmd_wheel_speed[k])), np.zeros(0)))
            put("/ground_truth_wrench", ns, m.wrench(ns, *log.wrench_true[k]))
            if tick % every["odom"] == 0:
                # the controller's odometry, as the live graph publishes it, and the truth apart
                x, y, yaw = log.odom_pose[k]
                put("/odom", ns, odometry(ns, (x, y, yaw), log.odometry[k]))
                put("/ground_truth_odom", ns, odometry(ns, log.pose[k], log.twist[k]))
                put("/tf", ns, m.TFMessage(transforms=[
                    m.transform(ns, ODOM_FRAME, ROBOT_FRAME, x, y, 0.0, yaw)]))
            if tick % every["goal"] == 0:
                rho, gamma = goal[k]
                goal_pose = (m.planar_pose(rho * math.cos(gamma), rho * math.sin(gamma), gamma)
                             if math.isfinite(rho) and math.isfinite(gamma) else m.planar_pose(0, 0, 0))
                put("/push_goal", ns, m.PoseStamped(header=m.header(ns, ROBOT_FRAME), pose=goal_pose))
                put("/push_path", ns, m.Path(header=m.header(ns, ROBOT_FRAME), poses=[
                    m.PoseStamped(header=m.header(ns, ROBOT_FRAME), pose=m.planar_pose(px, py, 0.0))
                    for px, py in push_path_points(rho, gamma, spacing)]))
            faults_or |= int(log.faults[k])
            shared_or |= int(shared[k])
            age = math.inf if last_scan_ns is None else (ns - last_scan_ns) / _NS
            oldest_scan = max(oldest_scan, age)
            if tick % every["diagnostics"] == 0:
                level, message, values = diagnostic_summary(
                    faults_or, int(log.status[k]), shared_or, oldest_scan, shared_control=shared_on,
                    scan_timeout=scan_timeout, mode=int(log.mode[k]))
                put("/diagnostics", ns, m.DiagnosticArray(header=m.header(ns, ""), status=[
                    m.DiagnosticStatus(level=level, name=DIAGNOSTIC_NAME, message=message,
                                       hardware_id="forceguide-sim",
                                       values=[m.KeyValue(key=a, value=b) for a, b in values])]))
                faults_or = shared_or = 0
                oldest_scan = 0.0
    except BaseException:
        writer.abort()
        raise
    writer.close()


def _scan_message(m: _Messages, ns: int, ranges: np.ndarray, laser: Mapping[str, Any]):
    return m.LaserScan(
        header=m.header(ns, LASER_FRAME), angle_min=float(laser["angle_min"]),
        angle_max=float(laser["angle_max"]), angle_increment=float(laser["angle_increment"]),
        time_increment=0.0, scan_time=float(laser["scan_time"]), range_min=float(laser["range_min"]),
        range_max=float(laser["range_max"]), ranges=np.asarray(ranges, dtype=np.float32),
        intensities=np.zeros(0, dtype=np.float32))


def _costmap_message(m: _Messages, ns: int, grid: np.ndarray, geometry: Mapping[str, Any]):
    cells = int(geometry["cells"])
    origin = float(geometry["origin"])
    return m.OccupancyGrid(
        header=m.header(ns, ROBOT_FRAME),
        info=m.MapMetaData(map_load_time=m.time(ns), resolution=float(geometry["resolution"]),
                           width=cells, height=cells, origin=m.planar_pose(origin, origin, 0.0)),
        data=costmap_data(grid))
