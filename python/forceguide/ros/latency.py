"""Latency of the composed graph: /joint_states in, /cmd_vel out (``forceguide bench``).

The graph runs as a robot runs it, ``forceguide ros up`` in its own process, on a ROS domain of
its own; this process drives it like a driver: joint states at 1 kHz stamped with the wall
clock, a clear 10 Hz scan, a forward push. Three figures:

* ``node``: in the graph, from the /joint_states callback's entry to the return of /cmd_vel's
  publish (the Controller tick and the message copies) -- what the issue's budget is about;
* ``stamp_to_cmd_vel``: from the driver's stamp (just before its publish) to /cmd_vel
  published: adds DDS delivery and the executor's wait;
* ``round_trip``: from the driver's publish to the arrival here of the /wheel_commands that
  answers it (matched by stamp): adds the way back and this process's own executor.
"""
from __future__ import annotations

import os
import random
import subprocess
import sys
import threading
import time

import numpy as np

__all__ = ["measure"]

_JOINTS = [f"steer_{i}" for i in range(4)] + [f"wheel_{i}" for i in range(4)]


def _percentiles(seconds: list[float]) -> dict[str, float]:
    a = np.asarray(seconds) * 1e3
    if a.size == 0:
        return {"samples": 0}
    return {"samples": int(a.size), "median_ms": float(np.median(a)),
            "p99_ms": float(np.percentile(a, 99)), "max_ms": float(a.max())}


def measure(seconds: float = 5.0, warmup: float = 1.0, rate_hz: float = 1000.0) -> dict:
    """Run the graph and drive it for ``warmup + seconds``; returns the figures (see module)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState, LaserScan

    from . import init

    domain = random.randint(101, 200)  # away from the tests' 1..100 and the default 0
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(domain)}
    graph = subprocess.Popen([sys.executable, "-m", "forceguide", "ros", "up",
                              "--duration", str(seconds + warmup + 20)], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    context = init([], domain_id=domain)
    node = Node("forceguide_latency_probe", context=context)
    try:
        pub = node.create_publisher(JointState, "/joint_states", QoSProfile(depth=10))
        scan_pub = node.create_publisher(LaserScan, "/scan", QoSProfile(depth=10))
        sent: dict[int, float] = {}
        round_trip: list[float] = []
        report: dict = {}
        measuring = threading.Event()

        def on_wheels(msg) -> None:
            arrival = time.perf_counter()
            t_sent = sent.pop(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, None)
            if t_sent is not None and measuring.is_set():
                round_trip.append(arrival - t_sent)

        def on_diagnostics(msg) -> None:
            for status in msg.status:
                report.update({kv.key: kv.value for kv in status.values})

        node.create_subscription(JointState, "/wheel_commands", on_wheels, QoSProfile(depth=1000))
        node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, QoSProfile(depth=10))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        spinner = threading.Thread(target=executor.spin, daemon=True)
        spinner.start()
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() == 0 or scan_pub.get_subscription_count() == 0:
            if graph.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the graph did not start")
            time.sleep(0.05)
        js, scan = JointState(), LaserScan()
        js.name = _JOINTS
        js.position, js.velocity, js.effort = [0.0] * 8, [0.0] * 8, [2.0, 2.0, -2.0, -2.0] + [0.0] * 4
        scan.angle_min, scan.angle_increment = -2.0943951, 4.1887902 / 682
        scan.angle_max = scan.angle_min + 682 * scan.angle_increment
        scan.range_min, scan.range_max = 0.05, 30.0
        scan.ranges = [8.0] * 683
        period = 1.0 / rate_hz
        n = int((seconds + warmup) * rate_hz)
        t0 = time.perf_counter()
        for k in range(n):
            ahead = t0 + k * period - time.perf_counter()
            if ahead > 0:
                time.sleep(ahead)
            if k == int(warmup * rate_hz):
                measuring.set()
            ns = time.time_ns()
            if k % int(rate_hz / 10) == 0:
                scan.header.stamp.sec, scan.header.stamp.nanosec = divmod(ns, 1_000_000_000)
                scan_pub.publish(scan)
            js.header.stamp.sec, js.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            sent[ns] = time.perf_counter()
            pub.publish(js)
        time.sleep(1.5)  # the last answers and a diagnostics report (1 Hz)
        executor.shutdown(timeout_sec=1.0)
    finally:
        node.destroy_node()
        context.try_shutdown()
        graph.terminate()
        graph.wait(timeout=10.0)

    def figures(prefix: str) -> dict:
        keys = ("samples", "median_ms", "p99_ms", "max_ms")
        return {k: float(report[f"{prefix}_{k}"]) for k in keys if f"{prefix}_{k}" in report}

    return {"node": figures("latency"), "stamp_to_cmd_vel": figures("stamp_to_cmd_vel"),
            "round_trip": _percentiles(round_trip), "sent": n,
            "answered": len(round_trip), "rate_hz": rate_hz,
            "targets_ms": {"median": 2.0, "p99": 5.0}}
