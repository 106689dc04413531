"""Test harness for the ROS 2 graph on real Fast DDS over loopback.

Every process started here (and this one) has ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, its
own ROS domain (a random one, so that two test runs on one machine do not hear each other) and
its own log folder.
"""
from __future__ import annotations

import math
import os
import random
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

import forceguide as fg
from test_controller import push_torques

JOINTS = [f"steer_{i}" for i in range(4)] + [f"wheel_{i}" for i in range(4)]
LOCKSTEP = 3          # [ticks] the answers the fake robot lets the graph owe it
LOCKSTEP_WAIT = 0.02  # [s] of wall time it waits for one, at most


_DOMAINS = random.Random(os.getpid() ^ time.time_ns()).sample(range(1, 101), 20)


def fresh_domain() -> int:
    """A ROS domain of its own for one graph and its test node (1..100, drawn per test run)."""
    return _DOMAINS.pop()


def ros_environment(tmp: Path) -> dict[str, str]:
    """The environment of this test process and its children (set before rclpy starts)."""
    env = {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_DOMAIN_ID": str(fresh_domain()),
        "ROS_LOG_DIR": str(tmp / "ros-log"),
        "ROS_HOME": str(tmp / "ros-home"),
        "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
    }
    os.environ.update(env)
    return dict(os.environ)


class Graph:
    """``forceguide ros up ...`` in a subprocess; ``stop()`` sends SIGTERM and waits."""

    def __init__(self, args: list[str], env: dict[str, str], cwd: Path, ready_line: str):
        self.process = subprocess.Popen([sys.executable, "-m", "forceguide", "ros", *args],
                                        env=env, cwd=cwd, stdout=subprocess.PIPE,
                                        stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        deadline = time.monotonic() + 30.0
        while not any(ready_line in line for line in self.lines):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.stop()
                raise RuntimeError("the graph did not start:\n" + "".join(self.lines))
            time.sleep(0.05)

    def _read(self) -> None:
        for line in self.process.stdout:
            self.lines.append(line)

    def stop(self, timeout: float = 10.0) -> int:
        """SIGTERM and the exit code; a graph that outlives `timeout` is killed (-9)."""
        if self.process.poll() is None:
            self.process.terminate()
        try:
            code = self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.process.kill()
            code = self.process.wait(timeout=5.0)
        self._reader.join(timeout=2.0)
        return code

    @property
    def output(self) -> str:
        return "".join(self.lines)


def wall_ranges(distance: float | None, beams: int = 683, fov: float = math.radians(240.0)):
    """LaserScan fields of a straight wall ``distance`` ahead of the laser (None: open space,
    every beam returning from 8 m)."""
    angles = -fov / 2 + np.arange(beams) * fov / (beams - 1)
    ranges = np.full(beams, 8.0)
    if distance is not None:
        ahead = np.cos(angles) > distance / 8.0
        ranges[ahead] = distance / np.cos(angles[ahead])
    return ranges.astype(np.float32), float(np.float32(-fov / 2)), float(np.float32(fov / (beams - 1)))


class FakeRobot:
    """A test node: ideal wheels (the measured angles and speeds are the last /wheel_commands)
    pushed with ``fx`` [N], at 1 kHz, with a 10 Hz laser seeing ``wall`` (None: open space).
    Since issue 11 the core checks the readings against physics, so the wheels are ideal within
    it: each tick a steering angle moves toward its command at most at the DEA's 2 rad/s (DDS
    delivers commands late and in bursts: angles that jumped to them would turn faster than any
    steering), and the drive adds to the commanded rolling speed the spin of the commanded
    steering (test_controller.ideal_wheels; a feedforward on the set points' rate over their
    stamps, as the simulated platform's drive does; DDS may drop or repeat a command).
    The wheels start where the graph's watchdog holds them (a graph that has driven a robot
    before holds its last steering), else at the Controller's rest configuration (Mode 3's),
    as a fresh graph's Controller. Like a ros2_control loop (read, update, write in one cycle),
    it sends a tick's joint states only once the graph has answered the one LOCKSTEP ticks
    before (or after LOCKSTEP_WAIT of wall time, as a robot whose controller is late): on a
    loaded host its time then runs slower than wall time, but the loop stays closed. It records
    every /cmd_vel and /diagnostics it hears, with the wall time of arrival."""

    def __init__(self, context):
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import JointState, LaserScan

        self.node = Node("fake_robot", context=context)
        self.geometry = fg.load_config().to_params().geometry
        self.pub_joints = self.node.create_publisher(JointState, "/joint_states", QoSProfile(depth=10))
        self.pub_scan = self.node.create_publisher(LaserScan, "/scan", QoSProfile(depth=10))
        self.cmd: list[tuple[float, float, float, float]] = []  # (arrival, vx, vy, wz)
        self.diagnostics: list[tuple[float, int, str]] = []  # (arrival, level, message)
        self.node.create_subscription(Twist, "/cmd_vel", self._on_cmd, QoSProfile(depth=1000))
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, QoSProfile(depth=100))
        self.node.create_subscription(JointState, "/wheel_commands", self._on_wheels, QoSProfile(depth=10))
        self.odom: list[tuple[float, float, str, str]] = []  # (x, vx, frame, child) of the graph's /odom
        self.node.create_subscription(Odometry, "/odom", self._on_odom, QoSProfile(depth=100))
        self._JointState, self._LaserScan = JointState, LaserScan
        params = fg.load_config().to_params()
        self.steer = np.array(fg.Supervisor(params.geometry, params.supervisor).default_steer(fg.Mode.ROTATION))
        self.speed = np.zeros(4)
        self.steer_cmd, self.speed_cmd = self.steer.copy(), np.zeros(4)
        self._cmd_stamp: int | None = None
        self._answered = threading.Condition()
        self._answered_ns = 0  # the stamp of the last /wheel_commands heard
        self._steer_rate = np.zeros(4)
        self._spin = np.array([w.arm_side * w.arm for w in self.geometry.wheels]) / self.geometry.wheel_radius
        self.fx = 0.0
        self.wall: float | None = None
        self.joints_on = self.scan_on = True
        self.blind = False           # every beam +inf: a covered laser
        self.stamp_jump_ns = 0       # added to the next /joint_states stamp only (then 0)
        self.heard_wheels = False
        self.ticks = 0               # 1 ms ticks the loop has run: the time of the stamps it sends
        self.joint_names = list(JOINTS)
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self._spinner = threading.Thread(target=self._spin_until_stopped, daemon=True)
        self._spinner.start()
        self._loop = threading.Thread(target=self._run, daemon=True)

    def _spin_until_stopped(self) -> None:
        # spin_once with a timeout, not Executor.spin: close() stops this loop and joins it
        # before the executor and the node go (rclpy's spin, shut down from another thread with
        # the node destroyed under it, was seen to busy-loop holding the GIL and starve the test)
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def _on_cmd(self, msg) -> None:
        self.cmd.append((time.monotonic(), msg.linear.x, msg.linear.y, msg.angular.z))

    def _on_odom(self, msg) -> None:
        with self.lock:
            self.odom.append((msg.pose.pose.position.x, msg.twist.twist.linear.x,
                              msg.header.frame_id, msg.child_frame_id))

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            self.diagnostics.append((time.monotonic(), status.level[0] if isinstance(status.level, bytes)
                                     else int(status.level), status.message))

    def _on_wheels(self, msg) -> None:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        with self.lock:
            steer = np.array(msg.position[:4])
            gap = (stamp - self._cmd_stamp) * 1e-9 if self._cmd_stamp is not None else 0.0
            if gap > 0.0:  # the set points' rate since the last command (0 for a jump: a hold)
                rate = (steer - self.steer_cmd) / gap
                self._steer_rate = rate if np.max(np.abs(rate)) <= 3.0 else np.zeros(4)
            self._cmd_stamp = stamp
            self.steer_cmd = steer
            self.speed_cmd = np.array(msg.velocity[4:8]) - self._spin * self._steer_rate
            self.heard_wheels = True
        with self._answered:
            self._answered_ns = stamp
            self._answered.notify_all()

    def wait_for_graph(self, timeout: float = 10.0) -> None:
        """Until discovery has matched both ways: the graph hears our joint states and scans, and
        we hear its commands (a first push whose /wheel_commands are lost turns no wheel)."""
        deadline = time.monotonic() + timeout
        while (self.pub_joints.get_subscription_count() == 0
               or self.pub_scan.get_subscription_count() == 0
               or self.node.count_publishers("/wheel_commands") == 0
               or self.node.count_publishers("/cmd_vel") == 0):
            assert time.monotonic() < deadline, "the graph's subscriptions never matched"
            time.sleep(0.05)

    def start(self) -> None:
        deadline = time.monotonic() + 0.2  # the watchdog holds the wheels every 10 ms
        while not self.heard_wheels and time.monotonic() < deadline:
            time.sleep(0.005)
        with self.lock:
            if self.heard_wheels:  # where the graph holds them
                self.steer = self.steer_cmd.copy()
            self.speed_cmd = np.zeros(4)  # at rest
        self._loop.start()

    def _run(self) -> None:
        js = self._JointState()
        scan = self._LaserScan()
        t0 = time.monotonic()
        stamp0 = time.time_ns()
        k = 0
        while not self._stop.is_set():
            k += 1
            self.ticks = k
            ahead = t0 + k * 1e-3 - time.monotonic()
            if ahead > 0:
                time.sleep(ahead)
            ns = stamp0 + k * 1_000_000
            self._await_answer(ns - LOCKSTEP * 1_000_000)
            if k % 100 == 1 and self.scan_on:
                ranges, angle_min, increment = wall_ranges(self.wall)
                if self.blind:
                    ranges = np.full_like(ranges, np.inf)
                scan.header.stamp.sec, scan.header.stamp.nanosec = divmod(ns, 1_000_000_000)
                scan.header.frame_id = "laser"
                scan.angle_min, scan.angle_increment = angle_min, increment
                scan.angle_max = float(np.float32(angle_min + (len(ranges) - 1) * increment))
                scan.range_min, scan.range_max = 0.05, 30.0
                scan.ranges = ranges.tolist()
                self.pub_scan.publish(scan)
            if not self.joints_on:
                continue
            with self.lock:  # one 1 ms tick of the wheels toward their commands
                self.steer = self.steer + np.clip(self.steer_cmd - self.steer, -2.0e-3, 2.0e-3)
                steer, speed = self.steer.copy(), self.speed_cmd.copy()
            torque = push_torques(self.geometry, steer, self.fx)
            jump, self.stamp_jump_ns = self.stamp_jump_ns, 0
            js.header.stamp.sec, js.header.stamp.nanosec = divmod(ns + jump, 1_000_000_000)
            js.name = self.joint_names
            js.position = steer.tolist() + [0.0] * 4
            js.effort = torque.tolist() + [0.0] * 4
            js.velocity = [0.0] * 4 + speed.tolist()
            self.pub_joints.publish(js)

    def cmd_since(self, t: float) -> np.ndarray:
        return np.array([c[1:] for c in list(self.cmd) if c[0] >= t]).reshape(-1, 3)

    def _await_answer(self, ns: int) -> None:
        """Until the graph has answered the joint states stamped ``ns`` (at most LOCKSTEP_WAIT)."""
        with self._answered:
            self._answered.wait_for(lambda: self._answered_ns >= ns or self._stop.is_set(),
                                    timeout=LOCKSTEP_WAIT)

    def robot_time(self) -> float:
        """Seconds of the stamps this robot has sent: the core's clock. On a loaded host the 1 kHz
        loop falls behind wall time (445 ticks in a second were seen), and so does the core."""
        return self.ticks * 1e-3

    def wait_until(self, predicate, timeout: float, robot_time: bool = False) -> float | None:
        """Seconds until ``predicate()`` holds (polled every 5 ms), None if it never does.

        ``robot_time``: ``timeout`` and the answer are in the robot's time (what the core runs
        on, for a wait on the core's own timing), bounded by 10 times it in wall time; else in
        wall time (what the graph's watchdog and DDS run on)."""
        clock = self.robot_time if robot_time else time.monotonic
        start, wall_deadline = clock(), time.monotonic() + (10.0 * timeout if robot_time else timeout)
        while clock() - start < timeout and time.monotonic() < wall_deadline:
            if predicate():
                return clock() - start
            time.sleep(0.005)
        return None

    def close(self) -> None:
        self._stop.set()
        for thread in (self._loop, self._spinner):
            if thread.is_alive():
                thread.join(timeout=2.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
