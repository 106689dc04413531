"""``forceguide ros watch``: what another ROS 2 process hears of the graph, a line at a time."""
from __future__ import annotations

import threading
from typing import Callable

from . import init, stop_on_signals
from .launch import _spin

__all__ = ["watch"]

_LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


def watch(*, rate: float = 2.0, allow_network: bool = False, duration: float | None = None,
          echo: Callable[[str], None] = print) -> None:
    """Print the latest /cmd_vel, /applied_wrench, /mode and /diagnostics ``rate`` times a second."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist, WrenchStamped
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from std_msgs.msg import UInt8

    if not rate > 0:
        raise ValueError(f"--rate must be > 0, got {rate}")
    context = init([], allow_network=allow_network)
    stop = threading.Event()
    restore_signals = stop_on_signals(stop.set)
    node = Node("forceguide_watch", context=context)
    last: dict = {}
    counts: dict = {}

    def keep(name):
        def callback(msg):
            last[name] = msg
            counts[name] = counts.get(name, 0) + 1
        return callback

    qos = QoSProfile(depth=10)
    for name, kind in (("cmd_vel", Twist), ("applied_wrench", WrenchStamped), ("mode", UInt8),
                       ("diagnostics", DiagnosticArray)):
        node.create_subscription(kind, name, keep(name), qos)

    def report() -> None:
        while not stop.wait(1.0 / rate):
            echo(_line(last, counts))

    printer = threading.Thread(target=report, daemon=True)
    printer.start()
    try:
        _spin(context, [node], stop, duration)
    finally:
        stop.set()
        printer.join(timeout=2.0)
        node.destroy_node()
        context.try_shutdown()
        restore_signals()


def _line(last: dict, counts: dict) -> str:
    parts = []
    if "cmd_vel" in last:
        c = last["cmd_vel"]
        parts.append(f"/cmd_vel vx {c.linear.x:+.3f} vy {c.linear.y:+.3f} wz {c.angular.z:+.3f}")
    if "applied_wrench" in last:
        w = last["applied_wrench"].wrench
        parts.append(f"/applied_wrench fx {w.force.x:+6.2f} fy {w.force.y:+6.2f} tz {w.torque.z:+5.2f}")
    if "mode" in last:
        parts.append(f"mode {last['mode'].data}")
    if "diagnostics" in last and last["diagnostics"].status:
        s = last["diagnostics"].status[0]
        level = s.level[0] if isinstance(s.level, bytes) else int(s.level)
        parts.append(f"{_LEVELS.get(level, level)}: {s.message}")
    heard = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    return " | ".join(parts) + f"   (heard: {heard})" if parts else "waiting for the graph's topics"
