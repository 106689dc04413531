"""The ROS 2 graph on real Fast DDS over loopback: the topic contract, the safety stops, the
watchdog, parameters, and the simulator bridge with a recording replayed offline.

The graph runs in a subprocess (``forceguide ros up``), as a robot runs it; this process is a
separate ROS 2 participant: a fake robot with ideal wheels, pushed forward.
"""
from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from conftest import require_extra

import forceguide as fg

rclpy = require_extra("rclpy", "ros")

from ros_support import JOINTS, FakeRobot, Graph, fresh_domain, ros_environment  # noqa: E402

READY = "Ctrl-C or SIGTERM stops."
ERROR = 2
PUSH = 20.0  # [N] forward: the virtual damper's steady speed F/D_TTF is far above v_max


def _restart_time() -> float:
    """Core time [s] from a (re)start with the wheels parallel to the first forward twist, since
    issue 11: the Controller starts in Mode 3 and first turns the wheels at rest to its tangent
    configuration (45 deg, a trapezoid at steer_rate and steer_accel), meanwhile holding the
    wrench (none is known yet), then sees the push for c_dwell and turns them back for Mode 1."""
    mc = fg.MotionControlParams()
    turn = (math.pi / 4) / mc.steer_rate + mc.steer_rate / mc.steer_accel
    return 2 * turn + fg.ModeSelectorParams().c_dwell


# A robot that restarts (each test's new one, after a silence, after bad joint states) has its
# wheels where the last test's Mode 1 left them, parallel: it moves after _restart_time() (1.73 s)
# of core time, no longer within 2 s once DDS and the 1 kHz loops' scheduling are added. The
# wait is in the fake robot's time (its stamps, the core's clock): on a loaded host its 1 kHz
# Python loop falls behind wall time, and a wall-time wait of 3.7 s once timed out in CI.
RESTART_TIMEOUT = _restart_time() + 2.0


@pytest.fixture(scope="module")
def ros_env(tmp_path_factory):
    return ros_environment(tmp_path_factory.mktemp("ros"))


@pytest.fixture(scope="module")
def context(ros_env):
    from forceguide.ros import init

    ctx = init([])
    yield ctx
    ctx.try_shutdown()


@pytest.fixture(scope="module")
def graph(ros_env, tmp_path_factory):
    g = Graph(["up"], ros_env, tmp_path_factory.mktemp("graph"), READY)
    yield g
    assert g.stop() == 0, g.output


@pytest.fixture
def robot(context, graph):
    r = FakeRobot(context)
    r.wait_for_graph()
    yield r
    r.close()
    time.sleep(0.3)  # let the watchdog see the silence before the next test's robot starts


def _forward_faster(cmd: np.ndarray, speed: float) -> bool:
    return cmd.size > 0 and bool(np.any(cmd[:, 0] > speed))


def _forward(cmd: np.ndarray) -> bool:
    return _forward_faster(cmd, 0.0)


def _push_until_moving(robot) -> None:
    """Start the robot pushed forward in open space; return once /cmd_vel moves it."""
    robot.fx = PUSH
    robot.start()
    _drives_again(robot)


def _error_naming(robot, word: str, since: float, timeout: float,
                  robot_time: bool = False) -> float | None:
    """Seconds until a /diagnostics ERROR naming ``word``, heard after ``since`` (None: none)."""
    return robot.wait_until(lambda: any(d[0] > since and d[1] == ERROR and word in d[2]
                                        for d in list(robot.diagnostics)), timeout=timeout,
                            robot_time=robot_time)


def _twist_is_zero_now(robot, timeout: float = 1.0) -> None:
    """The last 50 ms of /cmd_vel are all zero, within `timeout`: the core's clock runs on the
    joint states' stamps, which a slow host's 1 kHz test loop delivers late."""
    def zero() -> bool:
        cmd = robot.cmd_since(time.monotonic() - 0.05)
        return cmd.size > 0 and bool(np.all(cmd == 0.0))
    assert robot.wait_until(zero, timeout=timeout) is not None, "the twist is not zero"



def _drives_again(robot) -> None:
    t_on, ticks = time.monotonic(), robot.ticks
    took = robot.wait_until(lambda: _forward(robot.cmd_since(t_on)), timeout=RESTART_TIMEOUT,
                            robot_time=True)
    assert took is not None, (
        f"no forward /cmd_vel in {RESTART_TIMEOUT:.2f} s of the robot's time ({robot.ticks - ticks}"
        f" ticks in {time.monotonic() - t_on:.2f} s of wall time, {len(robot.cmd_since(t_on))}"
        f" twists heard); the last diagnostics: {list(robot.diagnostics)[-3:]}")


def test_a_forward_push_in_open_space_moves_forward_within_3_s(robot, graph):
    # the first robot starts at rest in Mode 3's configuration, as the graph's fresh Controller:
    # c_dwell and one turn of the wheels at rest to Mode 1's (issue 11), about 0.9 s of core time
    # (plus the slack of RESTART_TIMEOUT for a slow host)
    robot.fx = PUSH
    robot.start()
    t0 = time.monotonic()
    took = robot.wait_until(lambda: _forward(robot.cmd_since(t0)), timeout=3.0, robot_time=True)
    assert took is not None, "no forward /cmd_vel within 3 s of the robot's time:\n" + graph.output
    cmd = robot.cmd_since(t0)
    assert np.all(np.abs(cmd[:, 1]) < 1e-9)  # Mode 1: straight ahead, no sideways motion
    # the graph's /odom: the core's odometry of the wheels, which follow the commands here
    robot.wait_until(lambda: False, 0.3, robot_time=True)
    with robot.lock:
        odom = list(robot.odom)
    assert odom and {(f, c) for *_, f, c in odom} == {("odom", "base_link")}
    assert odom[-1][0] > 0.0 and odom[-1][1] > 0.0, odom[-1]  # moved forward, moving forward


def test_the_graph_offers_the_contracts_topics_with_their_types_and_qos(robot):
    """Every topic forceguide.contract gives the graph is published (or, the robot's, taken)
    by it under that name and type; /local_costmap is transient-local, so that a late RViz or
    Foxglove sees the last map at once."""
    from rclpy.qos import DurabilityPolicy

    from forceguide.contract import TOPICS

    node = robot.node
    mine = [t for t in TOPICS if t.live in ("graph", "robot")]
    assert {t.name for t in mine} >= {"joint_states", "scan", "cmd_vel", "wheel_commands", "odom"}
    deadline = time.monotonic() + 5.0
    missing = mine
    while missing and time.monotonic() < deadline:
        missing = [t for t in mine if not [
            i for i in (node.get_publishers_info_by_topic(t.path) if t.live == "graph"
                        else node.get_subscriptions_info_by_topic(t.path))
            if i.topic_type == t.type and i.node_name != "fake_robot"]]
        time.sleep(0.1)
    assert not missing, [t.path for t in missing]
    costmap = [i for i in node.get_publishers_info_by_topic("/local_costmap") if i.node_name != "fake_robot"]
    assert {i.qos_profile.durability for i in costmap} == {DurabilityPolicy.TRANSIENT_LOCAL}


def _sleep_robot(robot, seconds: float) -> None:
    """``seconds`` of the robot's time (its stamps: the core's clock), however slow the host."""
    robot.wait_until(lambda: False, seconds, robot_time=True)


def test_a_wall_0_2_m_ahead_stops_forward_motion(robot):
    # 0.2 m from the laser is 0.15 m from the footprint's front: within the safety margin and
    # stop_distance of it, so no shape is admissible (the map measures to the wall's returns;
    # farther, the platform creeps on and stops stop_distance before the margin)
    _push_until_moving(robot)
    robot.wall = 0.2
    t_wall = time.monotonic()
    # Timed in the graph's own time, the fake robot's 1 ms stamps: on a loaded host wall time runs
    # ahead of it (445 joint states in a wall second were seen), and a wall-clock wait checked the
    # stop's tail before the graph had lived it. The next scan (10 Hz), its delivery, the tail:
    _sleep_robot(robot, 1.0)
    t_check = time.monotonic()
    _sleep_robot(robot, 0.6)
    t_late = time.monotonic()
    _sleep_robot(robot, 0.4)
    cmd = robot.cmd_since(t_check)
    assert len(cmd) > 100, "the graph stopped answering"
    # Since issue 11 the stop goes through MotionControl's two 50 ms lags, whose tail
    # v0 (1 + s/tau) exp(-s/tau) is cut to zero below 1e-4 m/s (~12 tau): below 1e-3 m/s here,
    # exactly zero 0.6 s later (it was exactly zero here before).
    assert np.max(cmd[:, 0]) < 1e-3, f"forward speed {np.max(cmd[:, 0]):.4f} m/s with a wall 0.2 m ahead"
    late = robot.cmd_since(t_late)
    assert late.size and np.max(late[:, 0]) <= 0.0
    # stopped in front: from the wall's appearance the commanded motion covers less than the gap
    # between the footprint's front and the wall
    since = np.array([c[:2] for c in list(robot.cmd) if c[0] >= t_wall])  # (arrival, vx)
    travelled = np.sum(since[:-1, 1] * np.diff(since[:, 0]))
    grid = fg.load_config().occupancy_map
    assert travelled < 0.2 - (grid.footprint_half_x - grid.laser_x)


def test_silent_joint_states_zero_the_twist_with_an_error_then_recover(robot):
    _push_until_moving(robot)
    robot.joints_on = False
    t_off = time.monotonic()
    # 100 ms timeout + one 10 ms watchdog period (+ DDS): well within 0.3 s
    took = robot.wait_until(lambda: any(c[0] > t_off + 0.1 and c[1:] == (0.0, 0.0, 0.0)
                                        for c in list(robot.cmd)), timeout=1.0)
    assert took is not None and took < 0.3, f"no zero /cmd_vel after the silence (took {took})"
    assert _error_naming(robot, "joint_states", t_off, timeout=1.0) is not None
    time.sleep(0.3)
    later = robot.cmd_since(time.monotonic() - 0.25)
    assert later.size and np.all(later == 0.0), "the watchdog must keep the twist zero"
    robot.joints_on = True
    _drives_again(robot)


def test_a_stale_scan_zeroes_the_twist_with_an_error_then_recovers(robot):
    _push_until_moving(robot)
    robot.scan_on = False
    t_off = time.monotonic()
    # the last scan is up to 0.1 s old at t_off (of robot time: more of wall time on a loaded
    # host): stale 0.4 to 0.5 s later, by the graph's wall clock or the core's (the stamps), then
    # named by the 10 Hz diagnostics: 0.7 s (+ a loaded host's scheduling: 1.2 s were seen at
    # three times the load)
    took = _error_naming(robot, "scan", t_off, timeout=2.5)
    assert took is not None and took < 1.5, f"took {took} s"
    time.sleep(0.1)
    _twist_is_zero_now(robot)
    robot.scan_on = True
    _drives_again(robot)


def test_a_blind_laser_is_a_named_fault_that_stops_then_recovers(robot):
    _push_until_moving(robot)
    robot.blind = True  # every beam +inf: by default no valid beam, the scan is rejected
    t_off = time.monotonic()
    # the next scan (10 Hz) is rejected and the tick after it names the fault: within 0.1 s of
    # the robot's time (the core's clock: its stamps; a loaded host's 1 kHz loop lives it late,
    # 0.43 s of wall time were seen at a load of 4 on 2 cores) + 0.2 s for the graph
    took = _error_naming(robot, "laser", t_off, timeout=2.0, robot_time=True)
    assert took is not None and took < 0.1 + 0.2, f"no laser fault (took {took})"
    assert robot.wait_until(lambda: any(c[0] > t_off and c[1:] == (0.0, 0.0, 0.0)
                                        for c in list(robot.cmd)), timeout=1.0) is not None
    time.sleep(0.6)  # the last trusted scan is stale by now
    _twist_is_zero_now(robot)
    robot.blind = False
    _drives_again(robot)


def test_one_joint_state_stamped_far_ahead_does_not_poison_the_next(robot):
    # one message stamped 1000 s ahead (a driver's clock glitch): a dt fault for that tick, and
    # the next ones, stamped as before, drive again (it was made the time reference, once)
    _push_until_moving(robot)
    t_glitch = time.monotonic()
    for _ in range(6):  # DDS is best effort: one message may be lost, six are not
        robot.stamp_jump_ns = 1000 * 1_000_000_000
        time.sleep(0.05)
    assert _error_naming(robot, "", t_glitch, timeout=1.0) is not None, "the glitch is a fault"
    _drives_again(robot)
    time.sleep(0.3)
    assert robot.diagnostics[-1][1] != ERROR, robot.diagnostics[-3:]  # healthy again, and stays


def _answer(client, request, timeout: float = 5.0):
    done = threading.Event()
    future = client.call_async(request)
    future.add_done_callback(lambda _: done.set())
    assert done.wait(timeout), f"no answer from {client.srv_name} within {timeout} s"
    return future.result()


def _parameter_clients(robot, node):
    from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters

    clients = {kind: robot.node.create_client(srv, f"{node}/{kind}") for kind, srv in
               (("set_parameters", SetParameters), ("get_parameters", GetParameters),
                ("describe_parameters", DescribeParameters))}
    assert all(c.wait_for_service(timeout_sec=5.0) for c in clients.values())
    return clients


def _get_double(clients, name):
    from rcl_interfaces.srv import GetParameters

    return _answer(clients["get_parameters"], GetParameters.Request(names=[name])).values[0].double_value


def _set_double(clients, name, value):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    change = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
    return _answer(clients["set_parameters"], SetParameters.Request(parameters=[change])).results[0]


def test_a_parameter_set_on_the_live_graph_is_refused_with_the_reason(robot):
    """`ros2 param set` of a structural key on a running graph (the geometry: the state is in
    its coordinates): refused, naming why, and the value stays. (Changed by design: every key was
    read-only, motion_assistance.v_max the example; the core's keys that are not structural are
    live now, the next test.)"""
    from rcl_interfaces.srv import DescribeParameters

    name = "geometry.l_diag"
    clients = _parameter_clients(robot, "/user_force_control")
    before = _get_double(clients, name)
    result = _set_double(clients, name, before / 5.0)
    assert not result.successful and "read-only" in result.reason, result
    assert _get_double(clients, name) == before
    described = _answer(clients["describe_parameters"], DescribeParameters.Request(names=[name])).descriptors[0]
    assert described.read_only and "restart" in described.additional_constraints
    assert "coordinates" in described.additional_constraints  # why: config.STRUCTURAL's reason
    (shown,) = described.floating_point_range  # the schema's "in (0, 10]"
    assert 0.0 < shown.from_value < 1e-300 and shown.to_value == 10.0


def test_a_live_parameter_set_takes_effect_at_the_next_tick_or_is_refused_with_the_reason(robot):
    """`ros2 param set motion_assistance.v_max 0.12` while pushed at full speed: accepted, and
    /cmd_vel settles at the new limit with the platform still moving. A change that makes the configuration invalid (a jolt bound below
    the residual bound it widens) is refused naming the keys, and changes nothing."""
    name = "motion_assistance.v_max"
    clients = _parameter_clients(robot, "/user_force_control")
    before = _get_double(clients, name)
    _push_until_moving(robot)
    assert robot.wait_until(lambda: _forward_faster(robot.cmd_since(time.monotonic() - 0.05), 0.3),
                            timeout=5.0, robot_time=True) is not None
    try:
        result = _set_double(clients, name, 0.12)
        assert result.successful, result.reason
        assert _get_double(clients, name) == 0.12

        def at_new_limit() -> bool:
            cmd = robot.cmd_since(time.monotonic() - 0.05)
            return cmd.size > 0 and bool(np.all(cmd[:, 0] <= 0.12 + 1e-9)) and bool(np.all(cmd[:, 0] > 0.1))
        assert robot.wait_until(at_new_limit, timeout=3.0, robot_time=True) is not None, \
            robot.cmd_since(time.monotonic() - 0.05)[-5:]

        refused = _set_double(clients, "monitor.statics_residual_jolt_max", 1.0)
        assert not refused.successful and "monitor.statics_residual_jolt_max" in refused.reason, refused
        assert _get_double(clients, "monitor.statics_residual_jolt_max") == fg.InputMonitorParams().statics_residual_jolt_max
    finally:
        assert _set_double(clients, name, before).successful  # the module's graph, as it was


def test_joint_states_without_a_contract_joint_stop_and_name_it(robot):
    robot.fx = PUSH
    robot.joint_names = [n if n != "steer_2" else "steering_2" for n in JOINTS]
    robot.start()
    t0 = time.monotonic()
    assert _error_naming(robot, "steer_2", t0, timeout=2.0) is not None
    time.sleep(0.2)
    cmd = robot.cmd_since(t0)
    assert cmd.size and np.all(cmd == 0.0)
    robot.joint_names = list(JOINTS)
    _drives_again(robot)


@pytest.fixture
def own_domain(ros_env):
    """An environment and a context in a ROS domain of their own (away from ``graph``)."""
    from forceguide.ros import init

    domain = fresh_domain()
    ctx = init([], domain_id=domain)
    yield {**ros_env, "ROS_DOMAIN_ID": str(domain)}, ctx
    ctx.try_shutdown()


def test_the_parameters_file_reaches_the_nodes(own_domain, tmp_path):
    """A YAML with the TOML names sets the nodes' parameters: a lower speed limit caps /cmd_vel."""
    env, context = own_domain
    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    motion_assistance:\n      v_max: 0.1\n")
    g = Graph(["up", "--params", str(params)], env, tmp_path, READY)
    try:
        r = FakeRobot(context)
        r.wait_for_graph()
        r.fx = PUSH
        r.start()
        t0 = time.monotonic()
        # at the limit within a fresh graph's restart, then kept there for 1 s (robot time)
        fast = r.wait_until(lambda: _forward_faster(r.cmd_since(t0), 0.05), RESTART_TIMEOUT,
                            robot_time=True)
        r.wait_until(lambda: False, 1.0, robot_time=True)
        cmd = r.cmd_since(t0)
        r.close()
        assert fast is not None, "never faster than 0.05 m/s"
        assert np.max(cmd[:, 0]) <= 0.1 + 1e-9
    finally:
        assert g.stop() == 0, g.output


def test_a_namespace_and_a_stamped_cmd_vel_as_configured(own_domain, tmp_path):
    """ros.namespace puts the graph's topics under it; ros.cmd_vel_stamped makes /cmd_vel a
    TwistStamped, stamped with the joint state it answers, in base_frame."""
    from geometry_msgs.msg import TwistStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    env, context = own_domain
    config = tmp_path / "walker1.toml"
    config.write_text('[ros]\nnamespace = "/walker1"\ncmd_vel_stamped = true\n')
    g = Graph(["up", "--config", str(config)], env, tmp_path, READY)
    node = Node("namespace_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    heard = []
    try:
        node.create_subscription(TwistStamped, "/walker1/cmd_vel", heard.append, QoSProfile(depth=10))
        pub = node.create_publisher(JointState, "/walker1/joint_states", QoSProfile(depth=10))
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and not (node.get_publishers_info_by_topic("/walker1/cmd_vel")
                                                   and node.get_subscriptions_info_by_topic("/walker1/scan")):
            executor.spin_once(timeout_sec=0.05)
        (info,) = [i for i in node.get_publishers_info_by_topic("/walker1/cmd_vel")]
        assert info.topic_type == "geometry_msgs/msg/TwistStamped"
        assert node.get_publishers_info_by_topic("/cmd_vel") == []
        assert node.get_subscriptions_info_by_topic("/walker1/scan")
        msg = JointState(name=JOINTS, position=[0.0] * 8, velocity=[0.0] * 8, effort=[0.0] * 8)
        msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and not heard:
            pub.publish(msg)
            executor.spin_once(timeout_sec=0.05)
        assert heard, "no /walker1/cmd_vel answered the joint state:\n" + g.output
        stamped = [h for h in heard if (h.header.stamp.sec, h.header.stamp.nanosec) == (12, 345)]
        assert stamped and stamped[0].header.frame_id == "base_link"
    finally:
        executor.shutdown()
        node.destroy_node()
        assert g.stop() == 0, g.output


def test_a_bad_parameters_file_fails_before_starting(ros_env, tmp_path):
    from click.testing import CliRunner

    from forceguide.cli import main

    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    motion_assistance:\n      v_maxx: 0.1\n")
    result = CliRunner().invoke(main, ["ros", "up", "--params", str(params)])
    assert result.exit_code == 2
    assert "motion_assistance.v_maxx" in result.output and "v_max" in result.output


def test_sim_graph_record_and_replay(own_domain, tmp_path):
    """The newcomer's path: ``ros up --sim``, watch /cmd_vel and /applied_wrench from another
    process, record a bag, replay it offline: from an episode's start (the bridge pauses, the
    graph restarts from rest, and so does the replay), the replay gives the wheel commands the
    graph sent, tick for tick (matched by stamp)."""
    from click.testing import CliRunner
    from rosbags.highlevel import AnyReader

    from forceguide.cli import main
    from forceguide.ros.record import record

    env, _ = own_domain
    bag = tmp_path / "live_bag"
    counts = {}
    recorder = threading.Thread(target=lambda: counts.update(record(
        bag, ["/joint_states", "/scan", "/wheel_commands", "/scan_applied", "/applied_wrench",
              "/odom"],
        duration=15.0, announce=lambda s: None, domain_id=int(env["ROS_DOMAIN_ID"]))))
    recorder.start()
    time.sleep(1.0)
    g = Graph(["up", "--sim", "--layout", "1", "--subscribers", "2", "--episode", "3"], env,
              tmp_path, READY)
    try:
        recorder.join(timeout=30.0)
    finally:
        assert g.stop() == 0, g.output
    # 1 kHz, 10 Hz, 100 Hz and 50 Hz for the ~10 s of the graph's 15 s of recording: 3 s of
    # each at least (on a loaded host the graph steps fewer ticks, each with a longer dt: it
    # answered 4088 of 10280 joint states at three times the load, 4.75 s of telemetry)
    assert counts["/joint_states"] > 3000 and counts["/scan"] > 30, counts
    assert counts["/applied_wrench"] > 300 and counts["/odom"] > 150, counts
    # replay the ticks the graph ran (the stamps its /wheel_commands answer): DDS best effort
    # may drop an input when this 2-core machine is loaded, and the graph then steps the next
    # one with a longer dt -- the replay must do the same to be the same run
    out = tmp_path / "replay.csv"
    result = CliRunner().invoke(main, ["replay", "--bag", str(bag), "--out", str(out),
                                       "--ticks-from", "/wheel_commands"])
    assert result.exit_code == 0, result.output
    replayed = np.genfromtxt(out, delimiter=",", names=True)
    with AnyReader([bag]) as reader:
        live, inputs = {}, set()
        for conn, _, raw in reader.messages(connections=[c for c in reader.connections if c.topic
                                                         in ("/wheel_commands", "/joint_states")]):
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            if conn.topic == "/wheel_commands":  # the first: the watchdog repeats the last stamp
                live.setdefault(stamp, np.array(msg.velocity[4:8]))
            else:
                inputs.add(stamp)
    answered = sorted(s for s in live if s in inputs)  # the ticks the replay runs
    # one row per tick the graph ran, in order (t from the first, to the CSV's 10 digits)
    t_ns = answered[0] + replayed["t"] * 1e9
    assert len(t_ns) == len(answered) and np.max(np.abs(t_ns - np.array(answered))) < 1e3
    t_ns = answered
    # each episode from its start on (the first from the second episode's: however late
    # discovery let the recorder in, both the graph and the replay restarted from rest there),
    # up to the first wheel command whose joint state the recorder lost: the replay cannot run
    # that tick, and departs from the graph until the next episode's restart
    gaps = np.flatnonzero(np.diff(answered) > 100_000_000) + 1
    assert gaps.size, "no episode start in the recording"
    starts = [t_ns[int(i)] for i in gaps]
    ends = [*gaps[1:].tolist(), len(answered)]
    compared = []
    for k0, k_end in zip(gaps.tolist(), ends):
        lost = [s for s in sorted(live) if answered[k0] <= s < answered[k_end - 1] and s not in inputs]
        k1 = answered.index(max(a for a in answered if a < lost[0])) + 1 if lost else k_end
        compared.extend(range(k0, k1))
    # (one loss per episode on a loaded CI host left 1.6 s of one episode: the sum is asked)
    assert len(compared) > 1000, "under 1 s to compare: this machine is overloaded"
    speeds = np.stack([replayed[f"wheel_speed_cmd_{i}"] for i in range(4)], axis=1)
    same = [np.allclose(speeds[k], live[t_ns[k]], rtol=1e-8, atol=1e-9) for k in compared]
    assert all(same), f"the replay departs from the live run at tick {compared[same.index(False)]}"
    # Since issue 11 a restart from rest moves only after up to _restart_time() (1.73 s) of the
    # episode's 3 s (the mode's dwell, the wheels reconfiguring at rest), so the share of moving
    # ticks in a window cut to 2 s can be 13 %: the original bound (> 20 % of the ticks moving)
    # now applies to the ticks past it
    late = [k for k in compared
            if (t_ns[k] - max(s for s in starts if s <= t_ns[k])) * 1e-9 > _restart_time() + 0.2]
    assert len(late) > 50, "no tick late enough in an episode to compare"
    moving = np.mean([np.any(live[t_ns[k]] != 0.0) for k in late])
    assert moving > 0.2, "the simulated person never moved the robot"


def test_ctrl_c_stops_the_graph_cleanly(own_domain, tmp_path):
    import signal

    env, _ = own_domain
    g = Graph(["up"], env, tmp_path, READY)
    g.process.send_signal(signal.SIGINT)
    assert g.process.wait(timeout=10.0) == 0
    g.stop()
    assert "forceguide ros up: stopped" in g.output and "Traceback" not in g.output


def test_discovery_stays_on_loopback_unless_asked(monkeypatch):
    from forceguide.ros import discovery_range

    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    assert discovery_range() == "LOCALHOST"  # whatever the environment said
    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE")
    assert discovery_range(allow_network=True) == "SUBNET"  # ROS 2's own default
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")  # (never used to talk here)


def test_the_parameters_yaml_has_the_toml_names_and_round_trips(tmp_path):
    """`forceguide ros params` writes every key of the configuration under its TOML name; the
    file read back is the configuration it came from."""
    import yaml
    from click.testing import CliRunner

    from forceguide.cli import main
    from forceguide.config import SCHEMA, loads_config
    from forceguide.ros.params import read_params_file

    toml = tmp_path / "c.toml"
    toml.write_text("[motion_assistance]\nv_max = 0.4\n[local_planner]\nc_speed = 0.2\n")
    out = tmp_path / "p.yaml"
    result = CliRunner().invoke(main, ["ros", "params", "--config", str(toml), "--out", str(out)])
    assert result.exit_code == 0, result.output
    tree = yaml.safe_load(out.read_text())["/**"]["ros__parameters"]
    assert {f"{s}.{k}" for s, t in tree.items() for k in t} == {p.name for p in SCHEMA}
    back = read_params_file(out)
    assert back.motion_assistance.v_max == 0.4 and back.local_planner.c_speed == 0.2
    assert back.shared_control.enabled  # the graph's default: a ROS robot has its /scan
    assert back.to_dict() == loads_config(toml.read_text() + "[shared_control]\nenabled = true\n").to_dict()
