"""rosbag2 logs of simulator runs (MCAP), and offline replay of a bag through the controller.

Only the pure-Python ``rosbags`` library is used (imported when first needed), never rclpy: this
module imports anywhere, and the live ROS nodes reuse its plain functions
(:func:`diagnostic_summary`, :func:`push_path_points`, :func:`costmap_data`).

Writing (:func:`write_sim_bag`, ``forceguide sim push-test|path|corridor --bag DIR``): a rosbag2
folder (``metadata.yaml``, version 9, + one zstd-chunked ``.mcap`` file) with the ROS 2 Kilted
message definitions of rosbags' typestore. Every header stamp is the simulation time
t = tick x dt as exact integer nanoseconds (from 0), and every message's bag timestamp equals
its stamp (messages without a header: the tick's stamp). Topics (docs/bags.md has the table):

=====================  ==================================  ========  =====================
topic                  type                                rate      frame
=====================  ==================================  ========  =====================
/joint_states          sensor_msgs/msg/JointState          tick      base_link
/scan                  sensor_msgs/msg/LaserScan           laser     laser
/local_costmap         nav_msgs/msg/OccupancyGrid          laser     base_link (at the scan)
/cmd_vel               geometry_msgs/msg/Twist             tick      (base_link)
/user_cmd_vel          geometry_msgs/msg/Twist             tick      (base_link)
/applied_wrench        geometry_msgs/msg/WrenchStamped     tick      base_link
/ground_truth_wrench   geometry_msgs/msg/WrenchStamped     tick      base_link
/mode                  std_msgs/msg/UInt8                  tick      -
/wheel_commands        sensor_msgs/msg/JointState          tick      base_link
/push_goal             geometry_msgs/msg/PoseStamped       50 Hz     base_link
/push_path             nav_msgs/msg/Path                   50 Hz     base_link
/odom                  nav_msgs/msg/Odometry               100 Hz    odom -> base_link
/ground_truth_odom     nav_msgs/msg/Odometry               100 Hz    odom -> base_link
/tf                    tf2_msgs/msg/TFMessage              100 Hz    odom -> base_link
/tf_static             tf2_msgs/msg/TFMessage              once      base_link -> laser
/diagnostics           diagnostic_msgs/msg/DiagnosticArray 10 Hz     -
=====================  ==================================  ========  =====================

(tick = the control rate, 1 kHz by default; laser = 10 Hz by default.) JointState names are
``steer_0..3`` (position = steering angle [rad], effort = steering torque as sensed [N m]) and
``wheel_0..3`` (velocity = wheel angular speed [rad/s]) in the wheel order 0 front-left,
1 rear-left, 2 rear-right, 3 front-right; a value that is not measured (a steering rate, a
wheel's angle or torque) is NaN, not a made-up 0. /wheel_commands has the set points the same
way (steer_i position, wheel_i velocity) and no effort. /local_costmap is the controller's
own occupancy grid right after the scan (0 free, 100 occupied, -1 unknown), only when it ran
shared control. /ground_truth_wrench (the wrench applied to the simulated platform, reduced to
P) is logged at every tick like the estimate /applied_wrench, so that the estimator's delay
(a few ms) can be measured from the bag. /odom and /tf carry the controller's odometry (the
pose it integrates from the wheels, and the measured twist), as the live graph publishes it;
/ground_truth_odom the simulator's true pose and twist. The run's configuration (the whole
TOML, with ``shared_control.enabled`` as the controller really ran), the scenario, its options
and the seed go in the metadata's ``custom_data`` (keys ``forceguide.*``), so that a replay can
reproduce the run.

Replay (:func:`replay_bag`, ``forceguide replay --bag DIR --out OUT.csv``): /joint_states
(joints found by name, in any order) and /scan (if present) from any rosbag2 (MCAP or sqlite3,
from the simulator or a real robot), in header-stamp order, a scan before a joint state of the
same stamp (as in the simulator, where the scan reaches the controller before the tick's
step); dt of message k is (stamp[k] - stamp[k-1]) / 1e9 from the integer nanoseconds (message 0
uses message 1's), so a 1 ms tick replays with exactly the simulator's dt = 1e-3. The output is
the CSV replay's (:data:`forceguide.replay.OUTPUT_COLUMNS`, written atomically), with t [s]
counted from the first /joint_states stamp. A simulator bag replays to the same bits: the
laser's ranges and angles are float32 in the simulator too (``forceguide.sim.lidar``).
"""
from __future__ import annotations

import json
import math
import os
import shutil
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from forceguide.contract import (BAG_TOPICS, DIAGNOSTIC_ERROR, DIAGNOSTIC_NAME, DIAGNOSTIC_OK,
                                 DIAGNOSTIC_WARN, JOINT_NAMES, LASER_FRAME, LIVE_ONLY_TOPICS, NOT_MEASURED,
                                 ODOM_FRAME, ROBOT_FRAME, STEER_JOINTS, WHEEL_JOINTS, diagnostic_summary,
                                 topic as contract_topic)
from forceguide.jsonable import jsonable
from forceguide.leftovers import temporary_beside
from forceguide.replay import ReplayError, ReplaySummary, check_output, save_result, summarise

__all__ = [
    "TOPICS", "LIVE_TOPICS", "JOINT_NAMES", "STEER_JOINTS", "WHEEL_JOINTS", "CUSTOM_PREFIX", "BagError",
    "BagRecording", "BagReplay", "DIAGNOSTIC_OK", "DIAGNOSTIC_WARN", "DIAGNOSTIC_ERROR",
    "check_bag_target", "config_toml", "costmap_data", "diagnostic_summary", "push_path_points",
    "read_bag", "replay_bag", "run_bag", "bag_config", "write_sim_bag",
]

# The contract (topics, joints, frames, diagnostics) is forceguide.contract's; the names below
# are kept for the users of this module.
TOPICS = BAG_TOPICS
LIVE_TOPICS = LIVE_ONLY_TOPICS
GOAL_RATE_HZ = 50.0
ODOM_RATE_HZ = 100.0
DIAGNOSTICS_RATE_HZ = 10.0
CUSTOM_PREFIX = "forceguide."
FORMAT_VERSION = "1"

_JOINT_STATE = "sensor_msgs/msg/JointState"
_LASER_SCAN = "sensor_msgs/msg/LaserScan"
_NS = 1_000_000_000


class BagError(ValueError):
    """A bag that cannot be written (an existing folder, an unsuitable run); names the path."""


# --------------------------------------------------------------------------------------------
# Plain functions, shared with the live ROS nodes (diagnostic_summary is the contract's).


def push_path_points(rho: float, gamma: float, spacing: float) -> np.ndarray:
    """The path of a push goal (rho [m], gamma [rad]) as the core's PushIntent draws it: P, then
    points every ``spacing`` [m] along the arc through P tangent to x and through the goal,
    the last one the goal (rho cos gamma, rho sin gamma). (n, 2) [m], robot frame; only P for
    a zero goal, empty for a non-finite one."""
    from forceguide import _core

    rho, gamma = float(rho), float(gamma)
    if not (math.isfinite(rho) and math.isfinite(gamma)):
        return np.zeros((0, 2))
    ratio = 1.0 if abs(gamma) < 1e-8 else gamma / math.sin(gamma)
    arc_length = abs(rho) * ratio
    points = [(0.0, 0.0)]
    if arc_length >= 1e-9 * spacing:
        curvature = 0.0 if rho == 0.0 else 2.0 * math.sin(gamma) / rho
        step = -spacing if rho < 0.0 else spacing
        count = min(max(math.ceil(arc_length / spacing - 1e-9), 1), 128)
        for j in range(1, count):
            p = _core.arc_point(curvature, j * step)
            points.append((p.x, p.y))
        points.append((rho * math.cos(gamma), rho * math.sin(gamma)))
    return np.asarray(points, dtype=float)


def costmap_data(grid: np.ndarray) -> np.ndarray:
    """OccupancyMap.grid ((n, n) [iy, ix]: 0 unknown, 1 free, 2 occupied) as the int8 data of a
    nav_msgs/OccupancyGrid (row-major from the origin cell: -1 unknown, 0 free, 100 occupied)."""
    table = np.array([-1, 0, 100], dtype=np.int8)
    return table[np.asarray(grid, dtype=np.uint8).ravel()]


def config_toml(config, overrides: Mapping[str, Any] | None = None) -> str:
    """The whole configuration as TOML text (every key, floats exactly), ``overrides``
    ({"section.key": value}) applied: loads_config() of it gives the same Config."""
    from forceguide.config import _toml_value

    overrides = dict(overrides or {})
    lines = ["# forceguide configuration of a logged run (every key)"]
    for section, values in config.to_dict().items():
        lines += ["", f"[{section}]"]
        for key, value in values.items():
            value = overrides.pop(f"{section}.{key}", value)
            lines.append(f"{key} = {_toml_value(value)}")
    if overrides:
        raise KeyError(f"unknown configuration key(s) {sorted(overrides)}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# Writing.


@lru_cache(maxsize=1)
def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_KILTED)


def check_bag_target(path: str | Path) -> Path:
    """The bag folder to write: BagError if anything exists there (a bag is never overwritten)."""
    path = Path(path)
    if path.exists() or path.is_symlink():
        raise BagError(f"{path}: already exists; a bag is written into a new folder only "
                       "(remove it or choose another --bag)")
    return path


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


# --------------------------------------------------------------------------------------------
# Reading.


@dataclass
class BagRecording:
    """Wheel states and scans read from a bag (see :func:`read_bag`)."""

    path: Path
    stamps: np.ndarray          #: (N,) int64 header stamps of /joint_states [ns]
    steer_torque: np.ndarray    #: (N, 4) [N m]
    steer_angle: np.ndarray     #: (N, 4) [rad]
    wheel_speed: np.ndarray     #: (N, 4) [rad/s]
    scan_stamps: np.ndarray     #: (M,) int64 [ns]
    scans: list = field(default_factory=list)  #: M (ranges float64, angle_min, angle_max, angle_increment)
    custom: dict[str, str] = field(default_factory=dict)  #: metadata custom_data
    #: (M,) for each scan, the stamp of the joint state before which the live graph applied it
    #: (-1: never), from /scan_applied; None: follow ros.scan_delay
    scan_applied_at: np.ndarray | None = None
    topics: dict[str, str] = field(default_factory=dict)  #: topic -> message type

    @property
    def forceguide(self) -> dict[str, str]:
        """The ``forceguide.*`` custom_data of a simulator bag, without the prefix."""
        return {k[len(CUSTOM_PREFIX):]: v for k, v in self.custom.items() if k.startswith(CUSTOM_PREFIX)}

    def only(self, stamps: np.ndarray) -> "BagRecording":
        """The recording restricted to the joint states stamped ``stamps`` (scans all kept)."""
        keep = np.isin(self.stamps, stamps)
        if not keep.any():
            raise ReplayError(f"{self.path}: no joint state carries a stamp of the ticks topic")
        return replace(self, stamps=self.stamps[keep], steer_torque=self.steer_torque[keep],
                       steer_angle=self.steer_angle[keep], wheel_speed=self.wheel_speed[keep])

    @property
    def dt(self) -> np.ndarray:
        """(N,) the controller's dt of each message [s]: stamp differences from integer ns."""
        diffs = np.diff(self.stamps).astype(np.float64) / 1e9
        return np.concatenate((diffs[:1], diffs)) if diffs.size else diffs


def _where_stamp(ns: int) -> str:
    return f"{ns // _NS}.{ns % _NS:09d} s"


def read_bag(path: str | Path, *, joint_states_topic: str = "/joint_states",
             scan_topic: str | None = None, allow_nonfinite: bool = False,
             ticks_topic: str | None = None) -> BagRecording:
    """Read /joint_states (and /scan) from a rosbag2 folder, .mcap or .db3 file.

    ``scan_topic``: None reads "/scan" if the bag has it; a name must exist. Raises ReplayError
    (naming the bag, the topic and the 0-based message index) for anything that cannot be
    replayed: not a bag, a missing topic or joint, a wrong message type, header stamps that do
    not increase, and NaN/inf wheel values (unless ``allow_nonfinite``: then they reach the
    controller, which flags the tick and stops safely).

    ``ticks_topic``: keep only the joint states whose stamp a message of this topic carries --
    the live controller's ``/wheel_commands`` answer each joint state it stepped on with its
    stamp, so the replay runs the very ticks it ran (DDS may drop an input under load, and the
    controller then steps the next one with a longer dt)."""
    from rosbags.rosbag2 import Reader

    path = Path(path)
    if not path.exists():
        raise ReplayError(f"{path}: no such bag (a rosbag2 folder, .mcap or .db3 file)")
    try:
        reader = Reader(path)
        reader.open()
    except FileNotFoundError as exc:
        raise ReplayError(f"{path}: not a rosbag2 bag ({exc})") from None
    except Exception as exc:  # noqa: BLE001 - rosbags raises ReaderError and others on bad files
        raise ReplayError(f"{path}: not a readable rosbag2 bag: {exc}") from None
    try:
        recording = _read(reader, path, joint_states_topic, scan_topic, allow_nonfinite)
        if ticks_topic is not None:
            recording = recording.only(_stamps_of(reader, path, ticks_topic))
            recording = _with_scan_schedule(reader, recording)
        return recording
    finally:
        reader.close()


def _with_scan_schedule(reader, recording: BagRecording) -> BagRecording:
    """Where the live graph applied each scan (/scan_applied), if the bag recorded it: its
    ticks then meet the scans exactly as live, even one DDS delivered late."""
    ts = _typestore()
    wanted = [c for c in reader.connections if c.topic == "/scan_applied"]
    if not wanted:
        return recording
    at: dict[int, int] = {}
    for connection, _, raw in reader.messages(connections=wanted):
        msg = ts.deserialize_cdr(raw, connection.msgtype)
        at[int(msg.time_ref.sec) * _NS + int(msg.time_ref.nanosec)] = (
            int(msg.header.stamp.sec) * _NS + int(msg.header.stamp.nanosec))
    schedule = np.array([at.get(int(s), -1) for s in recording.scan_stamps], dtype=np.int64)
    return replace(recording, scan_applied_at=schedule)


def _stamps_of(reader, path: Path, topic: str) -> np.ndarray:
    """The header stamps [ns] of every message of ``topic`` (a stamped message type)."""
    ts = _typestore()
    wanted = [c for c in reader.connections if c.topic == topic]
    if not wanted:
        raise ReplayError(f"{path}: no topic {topic} to take the ticks from")
    out = []
    for connection, _, raw in reader.messages(connections=wanted):
        header = getattr(ts.deserialize_cdr(raw, connection.msgtype), "header", None)
        if header is None:
            raise ReplayError(f"{path}: {topic} ({connection.msgtype}) has no header stamps")
        out.append(int(header.stamp.sec) * _NS + int(header.stamp.nanosec))
    return np.asarray(out, dtype=np.int64)


def _read(reader, path: Path, joint_topic: str, scan_topic: str | None,
          allow_nonfinite: bool) -> BagRecording:
    ts = _typestore()
    topics = {c.topic: c.msgtype for c in reader.connections}
    listing = ", ".join(f"{t} ({ty})" for t, ty in sorted(topics.items())) or "none"
    if joint_topic not in topics:
        raise ReplayError(f"{path}: no topic {joint_topic} (the bag has: {listing}); name the "
                          "wheel states' topic with --joint-states-topic")
    if scan_topic is not None and scan_topic not in topics:
        raise ReplayError(f"{path}: no topic {scan_topic} (the bag has: {listing})")
    scan_topic = scan_topic or ("/scan" if "/scan" in topics else None)
    for topic, expected in ((joint_topic, _JOINT_STATE), (scan_topic, _LASER_SCAN)):
        if topic is not None and topics[topic] != expected:
            raise ReplayError(f"{path}: topic {topic} has type {topics[topic]}, expected {expected}")
    wanted = [c for c in reader.connections if c.topic in (joint_topic, scan_topic)]
    rows: list[tuple[float, ...]] = []
    stamps: list[int] = []
    scan_stamps: list[int] = []
    scans: list = []
    index: dict[str, int] | None = None
    names_seen: tuple[str, ...] | None = None
    try:
        for connection, _, raw in reader.messages(connections=wanted):
            is_joint = connection.topic == joint_topic
            where = f"{path}: {connection.topic} message {len(stamps) if is_joint else len(scans)}"
            try:
                msg = ts.deserialize_cdr(raw, connection.msgtype)
            except Exception as exc:  # noqa: BLE001
                raise ReplayError(f"{where}: cannot decode it as {connection.msgtype}: {exc}") from None
            ns = int(msg.header.stamp.sec) * _NS + int(msg.header.stamp.nanosec)
            if is_joint:
                if stamps and ns <= stamps[-1]:
                    raise ReplayError(
                        f"{where}: header stamp {_where_stamp(ns)} does not increase (previous "
                        f"message: {_where_stamp(stamps[-1])}); the controller's dt comes from "
                        "the stamps")
                names = tuple(msg.name)
                if names != names_seen:
                    index = _joint_index(names, where)
                    names_seen = names
                rows.append(_joint_row(msg, index, where, allow_nonfinite))
                stamps.append(ns)
            else:
                if scan_stamps and ns <= scan_stamps[-1]:
                    raise ReplayError(f"{where}: header stamp {_where_stamp(ns)} does not increase "
                                      f"(previous scan: {_where_stamp(scan_stamps[-1])})")
                scan_stamps.append(ns)
                scans.append((np.asarray(msg.ranges, dtype=np.float64), float(msg.angle_min),
                              float(msg.angle_max), float(msg.angle_increment)))
    except ReplayError:
        raise
    except Exception as exc:  # noqa: BLE001 - a truncated or corrupt storage file
        raise ReplayError(f"{path}: cannot read the bag: {exc}") from None
    if not stamps:
        raise ReplayError(f"{path}: topic {joint_topic} has no messages")
    data = np.asarray(rows, dtype=np.float64).reshape(len(rows), 3, 4)
    custom = getattr(getattr(reader.storage, "metadata", None), "custom", None) or {}
    return BagRecording(path=path, stamps=np.asarray(stamps, dtype=np.int64),
                        steer_torque=np.ascontiguousarray(data[:, 0]),
                        steer_angle=np.ascontiguousarray(data[:, 1]),
                        wheel_speed=np.ascontiguousarray(data[:, 2]),
                        scan_stamps=np.asarray(scan_stamps, dtype=np.int64), scans=scans,
                        custom={str(k): str(v) for k, v in custom.items()}, topics=topics)


def _joint_index(names: tuple[str, ...], where: str) -> dict[str, int]:
    missing = [j for j in JOINT_NAMES if j not in names]
    if missing:
        raise ReplayError(f"{where}: joint(s) {', '.join(missing)} missing (the message names "
                          f"{', '.join(names) or 'no joint'}; needs steer_0..3 and wheel_0..3)")
    return {j: names.index(j) for j in JOINT_NAMES}


def _joint_row(msg, index: dict[str, int], where: str, allow_nonfinite: bool) -> tuple[float, ...]:
    fields = (("effort", STEER_JOINTS, "steering torque"), ("position", STEER_JOINTS, "steering angle"),
              ("velocity", WHEEL_JOINTS, "wheel speed"))
    row: list[float] = []
    for attribute, joints, meaning in fields:
        values = getattr(msg, attribute)
        for joint in joints:
            i = index[joint]
            if i >= len(values):
                raise ReplayError(f"{where}: {attribute} has {len(values)} values for "
                                  f"{len(msg.name)} joints, none for {joint} ({meaning})")
            value = float(values[i])
            if not allow_nonfinite and not math.isfinite(value):
                raise ReplayError(f"{where}: {joint} {attribute} ({meaning}) is {value!r}, not a "
                                  "finite number (--allow-nonfinite passes it to the controller)")
            row.append(value)
    return tuple(row)


# --------------------------------------------------------------------------------------------
# Running.


def bag_config(recording: BagRecording, config=None) -> tuple[Any, str, list[str]]:
    """(Config, where it came from, warnings) for replaying ``recording``: ``config`` if given,
    else the one stored in a simulator bag's custom_data, else the defaults."""
    from forceguide.config import ConfigError, load_config, loads_config

    notes: list[str] = []
    stored = recording.forceguide.get("config_toml")
    if config is not None:
        source = str(config.path) if getattr(config, "path", None) else "the given configuration"
        try:
            differs = stored is not None and loads_config(stored).to_dict() != config.to_dict()
        except ConfigError:
            differs = True
        if differs:
            notes.append(f"{source} differs from the configuration the run used (stored in the "
                         "bag): the replay does not reproduce the recorded outputs")
    elif stored is not None:
        try:
            config = loads_config(stored)
        except ConfigError as exc:
            raise ReplayError(f"{recording.path}: the configuration stored in the bag is not "
                              f"valid here: {exc}") from None
        source = "the bag's custom_data (forceguide.config_toml)"
    else:
        config, source = load_config(), "defaults (the bag stores no forceguide configuration)"
    if recording.scans and not config.shared_control.enabled:
        notes.append(f"the bag has {len(recording.scans)} laser scans but shared_control.enabled "
                     f"is false in {source}: the controller ignores them")
    if recording.forceguide.get("wrench_source", "estimate") != "estimate":
        notes.append("the run was driven by the true wrench (wrench_source = "
                     f"{recording.forceguide['wrench_source']}); the replay uses the estimate, so "
                     "its twist differs from the recorded /cmd_vel")
    return config, source, notes


def run_bag(recording: BagRecording, config) -> dict[str, np.ndarray]:
    """Run the controller over a recording as the ROS graph runs it: every scan (update_scan)
    before the first joint state stamped at least ``ros.scan_delay`` later (or where
    /scan_applied says the graph applied it), a restart from rest after a silence longer than
    ``ros.joint_states_timeout``, then step(frame, dt). Returns the dict of ``Controller.run`` (the keys write_columns takes), t
    counted from the first stamp."""
    import forceguide as fg

    controller = fg.Controller(config)
    stamps = recording.stamps
    n = len(stamps)
    dts = recording.dt if n > 1 else np.array([1.0 / config.estimator.sample_rate_hz])
    frame = fg.Frame()
    torque_view, angle_view, speed_view = frame.steer_torque, frame.steer_angle, frame.wheel_speed
    scan_stamps, scans = recording.scan_stamps, recording.scans
    update_scan, step = controller.update_scan, controller.step
    rows = np.empty((n, len(_SCALARS) + 4 * len(_WHEELS)))
    # each scan goes in before the first joint state stamped at or after its slot: its stamp +
    # ros.scan_delay (the graph's rule), or where the live graph recorded applying it
    if recording.scan_applied_at is not None:
        order = [i for i in np.argsort(recording.scan_applied_at, kind="stable")
                 if recording.scan_applied_at[i] >= 0]  # -1: the graph never applied it
        slots = recording.scan_applied_at[order]
    else:
        order = list(range(len(scans)))
        slots = scan_stamps + round(float(config.ros.scan_delay) * 1e9)
    j, m = 0, len(order)
    # a silence longer than ros.joint_states_timeout: the live graph restarts its Controller
    # from rest at the next message (its watchdog stopped the robot meanwhile); so does this
    silence_ns = round(float(config.ros.joint_states_timeout) * 1e9)
    nominal_dt = 1.0 / float(config.estimator.sample_rate_hz)
    refs = None
    for k in range(n):
        dt = float(dts[k])
        if k and stamps[k] - stamps[k - 1] > silence_ns:
            controller.reset()
            dt = nominal_dt
        while j < m and slots[j] <= stamps[k]:
            update_scan(*scans[order[j]])
            j += 1
        torque_view[:] = recording.steer_torque[k]
        angle_view[:] = recording.steer_angle[k]
        speed_view[:] = recording.wheel_speed[k]
        cmd = step(frame, dt)
        if refs is None or refs[0] is not cmd:  # the Controller's own Command, updated in place
            e = cmd.estimate
            refs = (cmd, e.wrench, cmd.twist, cmd.user_twist, cmd.odometry, cmd.goal, cmd.goal.point,
                    e.torque_filtered, e.torque_net, e.inertial_force, e.rolling_force,
                    cmd.wheels.steer_angle, cmd.wheels.wheel_speed)
        _, w, tw, ut, od, goal, point, *wheel_views = refs
        rows[k, :len(_SCALARS)] = (
            0.0, w.fx, w.fy, w.tz, int(cmd.mode), tw.vx, tw.vy, tw.wz, ut.vx, ut.vy, ut.wz,
            od.vx, od.vy, od.wz, goal.rho, goal.gamma, point.x, point.y, cmd.faults, cmd.status)
        rows[k, len(_SCALARS):] = np.concatenate(wheel_views)
    out = {name: rows[:, i].copy() for i, name in enumerate(_SCALARS)}
    out["t"] = (stamps - stamps[0]).astype(np.float64) / 1e9
    base = len(_SCALARS)
    for i, name in enumerate(_WHEELS):
        out[name] = rows[:, base + 4 * i: base + 4 * i + 4].copy()
    return out


# The columns of Controller.run's result (python/bindings/core_bindings.cpp run_controller), in
# the order run_bag fills them.
_SCALARS = ("t", "fx", "fy", "tz", "mode", "vx", "vy", "wz", "user_vx", "user_vy", "user_wz",
            "odom_vx", "odom_vy", "odom_wz", "goal_rho", "goal_gamma", "goal_x", "goal_y",
            "faults", "status")
_WHEELS = ("torque_filtered", "torque_net", "inertial_force", "rolling_force", "steer_cmd",
           "wheel_speed_cmd")


@dataclass(frozen=True)
class BagReplay:
    """What :func:`replay_bag` did."""

    summary: ReplaySummary
    config: Any               #: the Config used
    config_source: str
    scans: int                #: laser scans applied
    warnings: tuple[str, ...] = ()


def replay_bag(bag: str | Path, out_csv: str | Path, config=None, *,
               joint_states_topic: str = "/joint_states", scan_topic: str | None = None,
               allow_nonfinite: bool = False, ticks_topic: str | None = None) -> BagReplay:
    """Replay a rosbag2 bag through the controller and write ``out_csv`` (OUTPUT_COLUMNS).

    ``config``: a Config, or None for the one stored in the bag (a simulator bag), else the
    defaults. Raises ReplayError (bad input: nothing is written, an existing ``out_csv`` is
    left as it was) or ConfigError."""
    bag, out_csv = Path(bag), Path(out_csv)
    check_output(out_csv)
    if bag.is_dir() and out_csv.resolve().is_relative_to(bag.resolve()):
        raise ReplayError(f"{out_csv}: is inside the bag {bag}; write the output elsewhere")
    recording = read_bag(bag, joint_states_topic=joint_states_topic, scan_topic=scan_topic,
                         allow_nonfinite=allow_nonfinite, ticks_topic=ticks_topic)
    cfg, source, notes = bag_config(recording, config)
    result = run_bag(recording, cfg)
    save_result(result, out_csv)
    applied = int(np.count_nonzero(recording.scan_stamps <= recording.stamps[-1]))
    return BagReplay(summarise(result), cfg, source, applied, tuple(notes))
