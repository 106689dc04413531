"""``azimut_sim``: the MuJoCo platform and a simulated person on ROS 2 topics, in real time.

The simulator's own closed loop (:class:`forceguide.sim.SimLoop`) runs with a stand-in for the
controller that publishes each tick's wheel states on /joint_states and applies the newest
/wheel_commands it has received; so the robot on the topics is exactly the one of
``forceguide sim corridor`` (the corridor, its obstacles and a blindfolded pusher who pushes
straight ahead and gives up when held still), only paced to the wall clock and driven by
whatever graph listens. Each episode lasts ``episode_seconds`` (or ends at the corridor's end
line or a collision); then the world resets and a new person (the next seed) starts, after a
0.25 s silence on /joint_states that makes the graph restart its Controller from rest.

Out: /joint_states (every 1 ms tick), /scan (10 Hz), /ground_truth_wrench (the applied wrench at
P, ``truth_rate_hz``), /ground_truth_odom (the true pose and twist, ``odom_rate_hz``; frame
odom, child base_link). In:
/wheel_commands. Stamps are the simulated hardware clock: the wall time of the episode's start
plus the simulated time, so ticks are exactly 1 ms apart.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

from forceguide.contract import NOT_MEASURED

__all__ = ["BridgeOptions", "SimBridge"]

_EPISODE_PAUSE = 0.25  #: [s] of silence before each episode (> ros.joint_states_timeout)


@dataclass(frozen=True)
class BridgeOptions:
    layout: int = 1               #: corridor layout K (0..19)
    seed: int = 0                 #: seed of the first episode (then +1 per episode)
    episode_seconds: float = 30.0
    person: str = "blindfolded"   #: "blindfolded" or "none" (push it yourself: publish nothing)
    truth_rate_hz: float = 100.0
    odom_rate_hz: float = 50.0
    real_time_factor: float = 1.0  #: wall pacing; above 1 runs faster than real time
    #: the first episode starts once this many nodes subscribe to /joint_states (the graph; a
    #: recorder too, to hold the run from its first tick), then 0.5 s for the rest of discovery
    subscribers: int = 1

    def validate(self) -> None:
        from forceguide.experiments.corridor import layout_positions

        layout_positions(self.layout)
        if self.person not in ("blindfolded", "none"):
            raise ValueError(f"person must be 'blindfolded' or 'none', got {self.person!r}")
        if isinstance(self.subscribers, bool) or not isinstance(self.subscribers, int) or self.subscribers < 0:
            raise ValueError(f"subscribers must be an integer >= 0, got {self.subscribers!r}")
        for name in ("episode_seconds", "truth_rate_hz", "odom_rate_hz", "real_time_factor"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite positive number, got {value!r}")


class _Wheels:
    def __init__(self, steer, speed):
        import numpy as np

        self.steer_angle, self.wheel_speed = np.asarray(steer, float), np.asarray(speed, float)


class _RemoteCommand:
    """What SimLoop reads of a Command; the fields the graph computes stay zero here."""

    def __init__(self, steer):
        import forceguide as fg

        self.wheels = _Wheels(steer, [0.0] * 4)
        zero = fg.Twist()
        self.twist = self.user_twist = self.odometry = zero
        self.estimate = fg.WrenchEstimate()
        self.mode, self.status, self.faults = 1, 0, 0


class _TopicController:
    """SimLoop's controller: publishes the sampled wheel states, returns the last command."""

    def __init__(self, bridge: "SimBridge"):
        self.bridge = bridge
        self.command: _RemoteCommand | None = None

    def reset(self) -> None:
        self.command = None

    def step(self, frame, dt: float):
        b = self.bridge
        if self.command is None:
            self.command = _RemoteCommand(list(frame.steer_angle))
        b.publish_state(frame)
        with b.lock:
            if b.wheel_command is not None:
                steer, speed = b.wheel_command
                self.command.wheels = _Wheels(steer, speed)
                b.wheel_command = None
        return self.command


class SimBridge:
    """The ``azimut_sim`` node and its real-time loop (:meth:`run` blocks; :meth:`stop` ends)."""

    def __init__(self, context, config, options: BridgeOptions = BridgeOptions()):
        from geometry_msgs.msg import WrenchStamped
        from nav_msgs.msg import Odometry
        from rclpy.node import Node
        from rclpy.qos import QoSProfile, qos_profile_sensor_data
        from sensor_msgs.msg import JointState, LaserScan

        from forceguide.contract import RELIABLE_DEPTH, topic

        from .messages import STEER_JOINTS, WHEEL_JOINTS
        from .params import declare_sections

        options.validate()
        self.options, self.config = options, config
        self.base_frame, self.odom_frame = config.ros.base_frame, config.ros.odom_frame
        self.node = Node("azimut_sim", context=context, namespace=config.ros.namespace or None)
        declare_sections(self.node, ("dea",), config)
        reliable = QoSProfile(depth=RELIABLE_DEPTH)
        name = {t: topic(t).name for t in ("joint_states", "scan", "ground_truth_wrench",
                                           "ground_truth_odom", "wheel_commands")}
        # the robot's side: it publishes the wheel states reliably (the graph takes either)
        self.pub_joints = self.node.create_publisher(JointState, name["joint_states"], reliable)
        self.pub_scan = self.node.create_publisher(LaserScan, name["scan"], qos_profile_sensor_data)
        self.pub_truth = self.node.create_publisher(WrenchStamped, name["ground_truth_wrench"], reliable)
        # the simulator's truth, beside the graph's own /odom (the wheels' odometry)
        self.pub_odom = self.node.create_publisher(Odometry, name["ground_truth_odom"], reliable)
        self.node.create_subscription(JointState, name["wheel_commands"], self.on_wheel_commands, reliable)
        self.msg_joints = JointState()
        self.msg_joints.name = list(STEER_JOINTS + WHEEL_JOINTS)
        self.msg_scan, self.msg_truth, self.msg_odom = LaserScan(), WrenchStamped(), Odometry()
        self.lock = threading.Lock()
        self.wheel_command: tuple[list[float], list[float]] | None = None
        self.stopping = threading.Event()
        self.episodes = 0
        self.loop = None
        self._t0_ns = 0

    # ------------------------------------------------------------------------- topics

    def on_wheel_commands(self, msg) -> None:
        from .messages import JointIndex, JointStateError

        try:
            index = JointIndex(msg.name)
            pos, vel = msg.position, msg.velocity
            steer = [pos[i] for i in index.steer]
            speed = [vel[i] for i in index.wheel]
        except (JointStateError, IndexError) as exc:
            self.node.get_logger().warning(f"ignoring /wheel_commands: {exc}", throttle_duration_sec=1.0)
            return
        if all(map(math.isfinite, steer + speed)):
            with self.lock:
                self.wheel_command = (steer, speed)

    def _stamp(self):
        from .messages import set_stamp

        return set_stamp, self._t0_ns + int(round(self.loop.t * 1e9))

    def publish_state(self, frame) -> None:
        set_stamp, ns = self._stamp()
        m = self.msg_joints
        set_stamp(m.header, ns, self.base_frame)
        angle, torque = frame.steer_angle.tolist(), frame.steer_torque.tolist()
        m.position = angle + [NOT_MEASURED] * 4  # what a wheel does not measure: NaN (the contract)
        m.effort = torque + [NOT_MEASURED] * 4
        m.velocity = [NOT_MEASURED] * 4 + frame.wheel_speed.tolist()
        self.pub_joints.publish(m)
        tick = self.loop.tick_in_run
        if tick % self._truth_every == 0:
            self._publish_truth(ns)
        if tick % self._odom_every == 0:
            self._publish_odom(ns)

    def _publish_truth(self, ns: int) -> None:
        from .messages import set_stamp

        fx, fy, tz = self.loop.platform.true_wrench() if self.loop.platform.push else (0.0, 0.0, 0.0)
        m = self.msg_truth
        set_stamp(m.header, ns, self.base_frame)
        m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z = fx, fy, tz
        self.pub_truth.publish(m)

    def _publish_odom(self, ns: int) -> None:
        from .messages import fill_odometry

        platform = self.loop.platform
        fill_odometry(self.msg_odom, ns, self.odom_frame, self.base_frame, platform.pose().tolist(),
                      platform.twist().tolist())
        self.pub_odom.publish(self.msg_odom)

    def on_scan(self, t: float, ranges, loop) -> None:
        from .messages import set_stamp

        laser = loop.laser
        _, ns = self._stamp()
        m = self.msg_scan
        set_stamp(m.header, ns, "laser")
        m.angle_min, m.angle_max = laser.angle_min, laser.angle_max
        m.angle_increment = laser.angle_increment
        m.scan_time = laser.period
        m.time_increment = 0.0
        m.range_min, m.range_max = laser.params.range_min, laser.params.range_max
        m.ranges = ranges.astype("float32").tolist()
        self.pub_scan.publish(m)

    # --------------------------------------------------------------------------- loop

    def stop(self) -> None:
        self.stopping.set()

    def _episode_loop(self, seed: int):
        from forceguide.experiments.corridor import CorridorLayout
        from forceguide.sim import SimLoop
        from forceguide.sim.people import BlindfoldedPusher

        corridor = CorridorLayout.of(self.options.layout)
        person = BlindfoldedPusher() if self.options.person == "blindfolded" else None
        loop = SimLoop(self.config, obstacles=corridor.obstacles(), person=person,
                       controller=_TopicController(self), seed=seed, laser=True,
                       on_scan=self.on_scan)
        loop.tick_in_run = 0
        return loop, corridor

    def wait_for_subscribers(self) -> None:
        """Until ``options.subscribers`` nodes listen to /joint_states (or :meth:`stop`)."""
        n = self.options.subscribers
        if n == 0:
            return
        self.node.get_logger().info(f"waiting for {n} subscriber(s) of /joint_states")
        while self.pub_joints.get_subscription_count() < n and not self.stopping.wait(0.05):
            pass
        self.stopping.wait(0.5)  # their other topics' discovery (e.g. /wheel_commands)

    def run(self, max_episodes: int | None = None) -> None:
        """Run episodes until :meth:`stop` (or ``max_episodes``)."""
        o = self.options
        self.wait_for_subscribers()
        while not self.stopping.is_set() and (max_episodes is None or self.episodes < max_episodes):
            # a pause longer than the graph's joint_states timeout: it restarts from rest, so
            # every episode is a fresh run (and a recording replays from any episode's start)
            if self.stopping.wait(_EPISODE_PAUSE):
                break
            self.loop, corridor = self._episode_loop(o.seed + self.episodes)
            self._truth_every = max(1, round(1.0 / (o.truth_rate_hz * self.loop.dt)))
            self._odom_every = max(1, round(1.0 / (o.odom_rate_hz * self.loop.dt)))
            self._t0_ns = time.time_ns()
            self.node.get_logger().info(
                f"episode {self.episodes}: corridor layout {corridor.index}, seed "
                f"{o.seed + self.episodes}, person {o.person}")
            wall0 = time.perf_counter()
            end_x = corridor.end_x
            dt, rtf = self.loop.dt, o.real_time_factor

            def pace(loop) -> bool:
                loop.tick_in_run += 1
                ahead = wall0 + loop.tick_in_run * dt / rtf - time.perf_counter()
                if ahead > 0:
                    time.sleep(ahead)  # releases the GIL: the executor thread takes messages
                return (self.stopping.is_set() or loop.collision
                        or loop.platform.pose()[0] > end_x)

            self.loop.run(o.episode_seconds, stop=pace)
            self.episodes += 1

    def destroy(self) -> None:
        self.node.destroy_node()
