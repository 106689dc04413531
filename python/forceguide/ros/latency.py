"""Latency of the composed graph: /joint_states in, /cmd_vel out (``forceguide bench``).

Three processes, as on a robot: the graph (``forceguide ros up``), a driver that only publishes
(joint states at 1 kHz stamped with the wall clock just before each publish, a clear 10 Hz
scan; ``python -m forceguide.ros.latency --send``), and this one, which only listens. All in a
ROS domain of their own. Figures, after a 1 s warm-up:

* ``node``: in the graph, from the /joint_states callback's entry to the return of /cmd_vel's
  publish (the Controller tick and the message copies) -- what the issue's budget is about;
* ``stamp_to_cmd_vel``: from the driver's stamp to /cmd_vel published: adds DDS delivery and
  the graph's executor waiting for its turn;
* ``stamp_to_answer``: from the driver's stamp to the arrival here of the /wheel_commands that
  answers it (same stamp): adds the way out to a third process.
"""
from __future__ import annotations

import argparse
import os
import random
import subprocess
import sys
import threading
import time

import numpy as np

from forceguide.contract import topic

__all__ = ["measure"]

_JOINTS = [f"steer_{i}" for i in range(4)] + [f"wheel_{i}" for i in range(4)]


def _percentiles(seconds: list[float]) -> dict[str, float]:
    a = np.asarray(seconds) * 1e3
    if a.size == 0:
        return {"samples": 0}
    return {"samples": int(a.size), "median_ms": float(np.median(a)),
            "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max())}


def _ros_env(domain: int) -> dict[str, str]:
    return {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(domain)}


def measure(seconds: float = 5.0, warmup: float = 1.0, rate_hz: float = 1000.0) -> dict:
    """Run the graph, drive it for ``warmup + seconds``; returns the figures (see module)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    from . import init

    domain = random.randint(101, 200)  # away from the tests' 1..100 and the default 0
    env = _ros_env(domain)
    graph = subprocess.Popen([sys.executable, "-m", "forceguide", "ros", "up",
                              "--duration", str(seconds + warmup + 30)], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    context = init([], domain_id=domain)
    node = Node("forceguide_latency_listener", context=context)
    sender = None
    try:
        answers: list[tuple[int, int]] = []  # (stamp, arrival) [ns, wall clock]
        report: dict = {}
        node.create_subscription(
            JointState, topic("wheel_commands").path,
            lambda m: answers.append((m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec,
                                      time.time_ns())), QoSProfile(depth=1000))

        def on_diagnostics(msg) -> None:
            for status in msg.status:
                report.update({kv.key: kv.value for kv in status.values})

        node.create_subscription(DiagnosticArray, topic("diagnostics").path, on_diagnostics, QoSProfile(depth=10))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        threading.Thread(target=executor.spin, daemon=True).start()
        sender = subprocess.Popen([sys.executable, "-m", "forceguide.ros.latency", "--send",
                                   str(seconds + warmup), str(rate_hz)], env=env,
                                  stdout=subprocess.PIPE, text=True)
        first = int(sender.stdout.readline())  # the wall-clock stamp of its first message
        if sender.wait(timeout=seconds + warmup + 60) != 0:
            raise RuntimeError("the latency bench's sender failed")
        time.sleep(1.5)  # the last answers and a diagnostics report (1 Hz)
        executor.shutdown(timeout_sec=1.0)
    finally:
        node.destroy_node()
        context.try_shutdown()
        for process in (sender, graph):
            if process is not None and process.poll() is None:
                process.terminate()
                process.wait(timeout=10.0)

    def figures(prefix: str) -> dict:
        keys = ("samples", "median_ms", "p99_ms", "max_ms")
        return {k: float(report[f"{prefix}_{k}"]) for k in keys if f"{prefix}_{k}" in report}

    start = first + int(warmup * 1e9)
    arrival_of: dict[int, int] = {}
    for stamp, arrival in answers:  # the first answer to each stamp (the watchdog repeats the last)
        arrival_of.setdefault(stamp, arrival)
    delays = [(arrival - stamp) * 1e-9 for stamp, arrival in arrival_of.items() if stamp >= start]
    sent = int(seconds * rate_hz)
    return {"node": figures("latency"), "stamp_to_cmd_vel": figures("stamp_to_cmd_vel"),
            "stamp_to_answer": _percentiles(delays), "sent": sent,
            "answered": len(delays), "rate_hz": rate_hz, "targets_ms": {"median": 2.0, "p99": 5.0}}


def _send(duration: float, rate_hz: float) -> None:
    """The driver: joint states (a forward push's steering torques) and a clear scan, paced."""
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState, LaserScan

    from . import init

    context = init([])
    node = Node("forceguide_latency_driver", context=context)
    pub = node.create_publisher(JointState, topic("joint_states").path, QoSProfile(depth=10))
    scan_pub = node.create_publisher(LaserScan, topic("scan").path, QoSProfile(depth=10))
    deadline = time.monotonic() + 30.0
    while pub.get_subscription_count() == 0 or scan_pub.get_subscription_count() == 0:
        if time.monotonic() > deadline:
            raise SystemExit("the graph did not start")
        time.sleep(0.05)
    js, scan = JointState(), LaserScan()
    js.name = _JOINTS
    js.position, js.velocity, js.effort = [0.0] * 8, [0.0] * 8, [2.0, 2.0, -2.0, -2.0] + [0.0] * 4
    scan.angle_min, scan.angle_increment = -2.0943951, 4.1887902 / 682
    scan.angle_max = scan.angle_min + 682 * scan.angle_increment
    scan.range_min, scan.range_max = 0.05, 30.0
    scan.ranges = [8.0] * 683
    period = 1.0 / rate_hz
    t0 = time.perf_counter()
    for k in range(int(duration * rate_hz)):
        ahead = t0 + k * period - time.perf_counter()
        if ahead > 0:
            time.sleep(ahead)
        ns = time.time_ns()
        if k == 0:
            print(ns, flush=True)
        if k % max(1, int(rate_hz / 10)) == 0:
            scan.header.stamp.sec, scan.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            scan_pub.publish(scan)
        js.header.stamp.sec, js.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        pub.publish(js)
    node.destroy_node()
    context.try_shutdown()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="forceguide latency bench: the driver side")
    parser.add_argument("--send", nargs=2, type=float, metavar=("SECONDS", "RATE_HZ"), required=True)
    _send(*parser.parse_args().send)
