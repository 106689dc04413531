"""rosbag2 logs of simulator runs, and the replay of a bag through the controller.

One short corridor run with shared control (module fixture, ~1-2 s) is logged as an MCAP bag
through the scenario's ``bag`` option; the tests read it back with rosbags' own Reader, replay
it, and check hand-made bags (sqlite3, as a real robot's might be) against the CSV replay.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import cli_runner
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

import forceguide as fg
from forceguide import bag as fgbag
from forceguide.cli import main
from forceguide.replay import OUTPUT_COLUMNS, ReplayError, replay

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "recording_push_turn_release.csv"
KILTED = get_typestore(Stores.ROS2_KILTED)
DURATION = 3.0  # [s] of the logged corridor run
NS = 1_000_000_000


def invoke(*args: str):
    return cli_runner().invoke(main, [str(a) for a in args])


def read_topics(path: Path) -> tuple[dict[str, list], dict[str, str]]:
    """{topic: [(bag timestamp, message)]} and {topic: type}, with rosbags' own Reader."""
    out: dict[str, list] = {}
    with Reader(path) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for connection, timestamp, raw in reader.messages():
            out.setdefault(connection.topic, []).append(
                (timestamp, KILTED.deserialize_cdr(raw, connection.msgtype)))
    return out, types


def stamp(msg) -> int:
    return msg.header.stamp.sec * NS + msg.header.stamp.nanosec


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The corridor, layout 1 (obstacles ahead of the start), shared control on, logged."""
    from forceguide.experiments import corridor

    tmp = tmp_path_factory.mktemp("corridor")
    config = fg.load_config()
    result = corridor.run(tmp / "run", config=config, seed=0, layout=1, time_limit=DURATION,
                          figure=False, bag=tmp / "bag")
    messages, types = read_topics(tmp / "bag")
    return {"result": result, "bag": tmp / "bag", "messages": messages, "types": types,
            "log": np.load(tmp / "run" / "timeseries.npz"), "tmp": tmp}


# --------------------------------------------------------------------------- the simulator bag


def test_sim_bag_has_every_topic_at_its_rate(run):
    messages, types = run["messages"], run["types"]
    assert types == {topic: msgtype for topic, (msgtype, _) in fgbag.TOPICS.items()}
    ticks = round(DURATION / 1e-3)
    assert run["result"].summary["outcome"] == "stopped"  # ran the whole DURATION
    counts = {topic: len(v) for topic, v in messages.items()}
    for topic in ("/joint_states", "/cmd_vel", "/user_cmd_vel", "/applied_wrench",
                  "/ground_truth_wrench", "/mode", "/wheel_commands"):
        assert counts[topic] == ticks, topic
    assert abs(counts["/scan"] - DURATION * 10) <= 1 and counts["/local_costmap"] == counts["/scan"]
    assert counts["/odom"] == counts["/ground_truth_odom"] == counts["/tf"] == ticks // 10
    assert counts["/push_goal"] == counts["/push_path"] == ticks // 20
    assert counts["/diagnostics"] == ticks // 100 and counts["/tf_static"] == 1
    for topic, items in messages.items():
        times = np.array([t for t, _ in items])
        if topic not in ("/tf_static",):
            assert np.all(np.diff(times) > 0), f"{topic}: bag timestamps must increase"
        for timestamp, msg in items:
            if hasattr(msg, "header"):
                assert stamp(msg) == timestamp, topic  # bag time = header stamp
    for _, msg in messages["/tf"] + messages["/tf_static"]:
        for tf in msg.transforms:
            assert stamp(tf) in {t for t, _ in messages["/odom"]} | {0}


def test_sim_bag_metadata_is_mcap_and_stores_the_run(run):
    from ruamel.yaml import YAML

    info = YAML(typ="safe").load((run["bag"] / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["storage_identifier"] == "mcap" and info["version"] >= 6  # custom_data: v6+
    (file,) = info["relative_file_paths"]
    assert file.endswith(".mcap") and (run["bag"] / file).read_bytes()[:5] == b"\x89MCAP"
    custom = info["custom_data"]
    assert custom["forceguide.scenario"] == "corridor" and custom["forceguide.seed"] == "0"
    stored = fg.config.loads_config(custom["forceguide.config_toml"])
    assert stored.shared_control.enabled  # as the controller really ran, not as the file said
    assert not fg.load_config().shared_control.enabled
    assert stored.ros.scan_delay == 0.0  # the simulator applies each scan at its own tick
    unchanged = {"shared_control": {}, "ros": {}}
    assert stored.to_dict() | unchanged == fg.load_config().to_dict() | unchanged
    assert '"layout": 1' in custom["forceguide.options"]
    assert not list(run["bag"].parent.glob(".bag.*")), "no staging folder is left behind"


def test_sim_bag_times_are_exact_nanoseconds_and_give_the_sims_dt(run):
    stamps = np.array([stamp(m) for _, m in run["messages"]["/joint_states"]])
    assert stamps[0] == 0 and np.all(np.diff(stamps) == 1_000_000)
    dt = np.diff(stamps) / 1e9
    assert np.all(dt == 1e-3) and 1e-3 == 1.0 / 1000.0  # the SimLoop's dt, bit for bit
    scan_stamps = np.array([stamp(m) for _, m in run["messages"]["/scan"]])
    assert np.all(scan_stamps % 100_000_000 == 0)  # every 100th tick: 10 Hz


def test_joint_states_carry_the_sensed_wheel_states(run):
    log = run["log"]
    (_, first), *_ = run["messages"]["/joint_states"]
    assert list(first.name) == list(fgbag.JOINT_NAMES) and first.header.frame_id == "base_link"
    rows = np.array([np.concatenate((m.position[:4], m.effort[:4], m.velocity[4:]))
                     for _, m in run["messages"]["/joint_states"]])
    np.testing.assert_array_equal(rows, np.hstack((log["steer_angle"], log["steer_torque"],
                                                   log["wheel_speed"])))
    # Mode 3 at rest: the wheels tangent to the circle through the steering axes
    np.testing.assert_allclose(np.abs(first.position[:4]), math.pi / 4, atol=1e-3)
    assert np.all(np.isnan(first.position[4:])) and np.all(np.isnan(first.velocity[:4]))


def test_scans_are_float32_in_the_sim_and_in_the_bag(run):
    log = run["log"]
    scans = [m for _, m in run["messages"]["/scan"]]
    first = scans[0]
    assert first.header.frame_id == "laser"
    assert first.angle_min < 0 < first.angle_max and first.range_max == np.float32(5.6)
    beams = len(first.ranges)
    assert first.angle_min + (beams - 1) * first.angle_increment == pytest.approx(first.angle_max, abs=1e-6)
    np.testing.assert_array_equal(np.array([s.ranges for s in scans], dtype=np.float64), log["scans"])
    finite = np.isfinite(log["scans"])
    assert np.array_equal(log["scans"][finite].astype(np.float32), log["scans"][finite])
    # the obstacle 1.2 m ahead of the entrance is seen straight ahead (robot at x = -0.6)
    ahead = np.argmin(np.abs(first.angle_min + first.angle_increment * np.arange(beams)))
    assert first.ranges[ahead] == pytest.approx(1.2 - 0.2 + 0.6 - 0.27, abs=0.05)


def _planar(msg):
    pose = msg.pose.pose
    return pose.position.x, pose.position.y, 2 * math.atan2(pose.orientation.z, pose.orientation.w)


def test_odom_is_the_controllers_odometry_and_follows_the_true_motion(run):
    """/odom starts at the origin of the odometry frame and moves as the simulator's true pose
    does, seen from the start: wheels that do not slip integrate to the true path (to 2 % of the
    distance driven), while /ground_truth_odom is in the world."""
    odom = [_planar(m) for _, m in run["messages"]["/odom"]]
    truth = [_planar(m) for _, m in run["messages"]["/ground_truth_odom"]]
    assert odom[0] == pytest.approx((0.0, 0.0, 0.0), abs=1e-3)
    x0, y0, yaw0 = truth[0]
    c, s = math.cos(yaw0), math.sin(yaw0)
    seen = [(c * (x - x0) + s * (y - y0), -s * (x - x0) + c * (y - y0)) for x, y, _ in truth]
    driven = sum(math.dist(a, b) for a, b in zip(seen, seen[1:]))
    assert driven > 0.1, "the platform moved"
    error = max(math.dist(o[:2], t) for o, t in zip(odom, seen))
    assert error <= 0.02 * driven, (error, driven)
    for _, msg in run["messages"]["/odom"] + run["messages"]["/ground_truth_odom"]:
        assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")


def test_costmap_marks_the_obstacles_the_laser_sees(run):
    """Occupied cells of /local_costmap lie on obstacles or walls (world frame, via the
    simulator's /ground_truth_odom)."""
    from forceguide.experiments.corridor import CorridorLayout

    odom = {t: m for t, m in run["messages"]["/ground_truth_odom"]}
    boxes = [(b.center, b.size) for b in CorridorLayout.of(1).obstacles()]
    near, total = 0, 0
    for t, grid in run["messages"]["/local_costmap"]:
        data = np.asarray(grid.data).reshape(grid.info.height, grid.info.width)
        assert set(np.unique(data)) <= {-1, 0, 100}
        assert data[data.shape[0] // 2, data.shape[1] // 2] == 0, "the robot stands on free cells"
        iy, ix = np.nonzero(data == 100)
        res = grid.info.resolution
        x = grid.info.origin.position.x + (ix + 0.5) * res
        y = grid.info.origin.position.y + (iy + 0.5) * res
        pose = odom[t].pose.pose
        yaw = 2 * math.atan2(pose.orientation.z, pose.orientation.w)
        wx = pose.position.x + math.cos(yaw) * x - math.sin(yaw) * y
        wy = pose.position.y + math.sin(yaw) * x + math.cos(yaw) * y
        gap = np.full(wx.shape, np.inf)
        for (cx, cy, *_), (sx, sy, *_) in boxes:
            dx = np.maximum(np.abs(wx - cx) - sx / 2, 0.0)
            dy = np.maximum(np.abs(wy - cy) - sy / 2, 0.0)
            gap = np.minimum(gap, np.hypot(dx, dy))
        near += int(np.count_nonzero(gap <= res))
        total += gap.size
    assert total > 100, "the obstacles are in the map"
    assert near >= 0.98 * total


def test_push_goal_and_diagnostics_follow_the_command(run):
    log = run["log"]
    goals = run["messages"]["/push_goal"]
    paths = run["messages"]["/push_path"]
    spacing = fg.load_config().push_intent.path_spacing
    moving = 0
    for (t, goal), (_, path) in zip(goals, paths):
        k = t // 1_000_000
        rho, gamma = log["goal"][k]
        p = goal.pose.position
        assert (p.x, p.y) == pytest.approx((rho * math.cos(gamma), rho * math.sin(gamma)), abs=1e-12)
        points = np.array([(q.pose.position.x, q.pose.position.y) for q in path.poses])
        assert tuple(points[0]) == (0.0, 0.0) and tuple(points[-1]) == pytest.approx((p.x, p.y))
        if len(points) > 2:
            moving += 1
            assert np.all(np.hypot(*np.diff(points, axis=0).T) <= spacing + 1e-9)
    assert moving > 0, "the person pushed: there is a goal ahead"
    levels = {m.status[0].level for _, m in run["messages"]["/diagnostics"]}
    assert levels <= {fgbag.DIAGNOSTIC_OK, fgbag.DIAGNOSTIC_WARN}  # no fault in the run


# ------------------------------------------------------------------------------- the replay


def test_replay_reproduces_the_recorded_outputs(run, tmp_path):
    messages = run["messages"]
    recording = fgbag.read_bag(run["bag"])
    config, source, notes = fgbag.bag_config(recording)
    assert "custom_data" in source and not notes and config.shared_control.enabled
    result = fgbag.run_bag(recording, config)
    cmd = np.array([(m.linear.x, m.linear.y, m.angular.z) for _, m in messages["/cmd_vel"]])
    wheels = np.array([np.concatenate((m.position[:4], m.velocity[4:]))
                       for _, m in messages["/wheel_commands"]])
    mode = np.array([m.data for _, m in messages["/mode"]])
    replayed = np.column_stack((result["vx"], result["vy"], result["wz"]))
    assert np.max(np.abs(replayed - cmd)) <= 1e-12
    assert np.max(np.abs(np.hstack((result["steer_cmd"], result["wheel_speed_cmd"])) - wheels)) <= 1e-12
    assert np.array_equal(result["mode"], mode)
    # shared control acted in this run, so the scans mattered: without them the twist differs
    assert np.any(run["log"]["shared"] & fg.SHARED_LIMITED)
    off = fg.config.loads_config("[shared_control]\nenabled = false\n")
    assert np.max(np.abs(fgbag.run_bag(recording, off)["vx"] - cmd[:, 0])) > 0.05

    out = tmp_path / "replay.csv"
    done = invoke("replay", "--bag", run["bag"], "--out", out)
    assert done.exit_code == 0, done.output
    assert "30 scans" in done.stdout and "custom_data" in done.stdout and done.stderr == ""
    table = np.genfromtxt(out, delimiter=",", names=True)
    assert tuple(table.dtype.names) == OUTPUT_COLUMNS
    np.testing.assert_allclose(table["vx"], cmd[:, 0], rtol=1e-9, atol=1e-12)  # %.10g in the CSV


def test_a_recorded_scan_schedule_is_followed_where_the_delay_rule_would_differ(run):
    """The live graph's /scan_applied (where it applied each scan) overrides ros.scan_delay:
    every scan applied 7 ticks late replays as scans stamped 7 ms later under the stamp rule,
    and a scan marked never applied is left out."""
    from dataclasses import replace

    recording = fgbag.read_bag(run["bag"])
    config, _, _ = fgbag.bag_config(recording)  # ros.scan_delay = 0: the simulator's own rule
    late = 7_000_000
    scheduled = replace(recording, scan_applied_at=recording.scan_stamps + late)
    shifted = replace(recording, scan_stamps=recording.scan_stamps + late)
    a, b = fgbag.run_bag(scheduled, config), fgbag.run_bag(shifted, config)
    assert np.array_equal(a["vx"], b["vx"]) and np.array_equal(a["wheel_speed_cmd"], b["wheel_speed_cmd"])
    assert not np.array_equal(a["vx"], fgbag.run_bag(recording, config)["vx"])
    skip_all = replace(recording, scan_applied_at=np.full(len(recording.scan_stamps), -1))
    no_scans = replace(recording, scan_stamps=recording.scan_stamps[:0], scans=[])
    assert np.array_equal(fgbag.run_bag(skip_all, config)["vx"], fgbag.run_bag(no_scans, config)["vx"])


def _example_wheels(rows: int) -> dict[str, np.ndarray]:
    data = np.genfromtxt(EXAMPLE, delimiter=",", names=True, max_rows=rows)
    return {s: np.column_stack([data[f"{s}_{i}"] for i in range(4)])
            for s in ("steer_torque", "steer_angle", "wheel_speed")}


def write_bag(path: Path, wheels: dict[str, np.ndarray], stamps, *, storage=StoragePlugin.SQLITE3,
              topic="/joint_states", msgtype="sensor_msgs/msg/JointState", mutate=None, seed=1):
    """A bag as a real robot's driver might write it (Humble definitions, sqlite3): the
    joints in a different order in every message, an extra joint, and each message recorded
    (bag timestamp) 0.1 ms after its header stamp, in the order received."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    rng = np.random.default_rng(seed)
    names = list(fgbag.JOINT_NAMES) + ["caster"]
    received = np.maximum.accumulate(np.asarray(stamps, dtype=np.int64)) + 100_000 + np.arange(len(stamps))
    with Writer(path, version=8, storage_plugin=storage) as writer:
        conn = writer.add_connection(topic, msgtype, typestore=store)
        for k, ns in enumerate(stamps):
            order = rng.permutation(len(names))
            values = {"position": list(wheels["steer_angle"][k]) + [0.0] * 4 + [0.1],
                      "velocity": [0.0] * 4 + list(wheels["wheel_speed"][k]) + [0.2],
                      "effort": list(wheels["steer_torque"][k]) + [0.0] * 4 + [0.3]}
            fields = {"name": [names[i] for i in order],
                      **{key: np.array([v[i] for i in order]) for key, v in values.items()}}
            if mutate is not None:
                mutate(k, fields)
            header = T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=int(ns // NS), nanosec=int(ns % NS)),
                frame_id="base_link")
            if msgtype == "sensor_msgs/msg/JointState":
                msg = T[msgtype](header=header, **fields)
            else:
                msg = T[msgtype](data="not a joint state")
            writer.write(conn, int(received[k]), store.serialize_cdr(msg, msgtype))
    return path


def test_a_real_robots_bag_replays_like_the_same_csv(tmp_path):
    # 512 Hz: 1953125 ns a sample, so the CSV's t = k / 512 and the bag's integer stamps give
    # the controller the very same dt (a 1 kHz CSV's decimal t would not, by a few ulp)
    n = 1500
    wheels = _example_wheels(n)
    k = np.arange(n)
    t = k / 512.0
    header = ["t"] + [f"{s}_{i}" for s in ("steer_torque", "steer_angle", "wheel_speed") for i in range(4)]
    lines = [",".join(header)] + [",".join(repr(float(v)) for v in (t[j], *wheels["steer_torque"][j],
                                                                       *wheels["steer_angle"][j],
                                                                       *wheels["wheel_speed"][j]))
                                  for j in range(n)]
    (tmp_path / "rec.csv").write_text("\n".join(lines) + "\n")
    epoch = 1_700_000_000 * NS  # a robot's wall-clock stamps
    bag = write_bag(tmp_path / "robot_bag", wheels, epoch + k * 1_953_125)
    replay(tmp_path / "rec.csv", tmp_path / "from_csv.csv")
    done = invoke("replay", "--bag", bag, "--out", tmp_path / "from_bag.csv")
    assert done.exit_code == 0, done.output
    assert "defaults (the bag stores no forceguide configuration)" in done.stdout
    assert "512 Hz" in done.stderr  # the filters' rate warning, as for a CSV
    assert (tmp_path / "from_bag.csv").read_bytes() == (tmp_path / "from_csv.csv").read_bytes()
    table = np.genfromtxt(tmp_path / "from_bag.csv", delimiter=",", names=True)
    assert set(table["mode"]) >= {1, 3}, "the push moved the platform: a real replay"


def test_mcap_and_sqlite3_bags_replay_alike(tmp_path):
    wheels = _example_wheels(300)
    stamps = np.arange(300) * 1_000_000
    a = fgbag.run_bag(fgbag.read_bag(write_bag(tmp_path / "a", wheels, stamps)), fg.load_config())
    b = fgbag.run_bag(fgbag.read_bag(write_bag(tmp_path / "b", wheels, stamps,
                                               storage=StoragePlugin.MCAP)), fg.load_config())
    assert all(np.array_equal(a[key], b[key]) for key in a)


def _missing_joint(k, fields):
    if k == 3:
        j = fields["name"].index("wheel_2")
        del fields["name"][j]
        for key in ("position", "velocity", "effort"):
            fields[key] = np.delete(fields[key], j)


def _nan_torque(k, fields):
    if k == 7:
        fields["effort"][fields["name"].index("steer_1")] = math.nan


def _short_effort(k, fields):
    if k == 2:
        fields["effort"] = np.zeros(0)


BAD_BAGS = {
    "missing topic": (dict(topic="/wheels"), "no topic /joint_states"),
    "wrong type": (dict(msgtype="std_msgs/msg/String"), "has type std_msgs/msg/String"),
    "missing joint": (dict(mutate=_missing_joint), "message 3: joint(s) wheel_2 missing"),
    "repeated stamp": (dict(stamps=[0, 1, 2, 3, 4, 4, 6, 7, 8, 9]), "message 5: header stamp"),
    "going back": (dict(stamps=[0, 1, 2, 3, 4, 5, 6, 2, 8, 9]), "message 7: header stamp"),
    "nan": (dict(mutate=_nan_torque), "message 7: steer_1 effort (steering torque) is nan"),
    "no effort": (dict(mutate=_short_effort), "message 2: effort has 0 values"),
}


@pytest.mark.parametrize("case", sorted(BAD_BAGS))
def test_bad_bags_exit_2_naming_the_problem(tmp_path, case):
    options, fragment = BAD_BAGS[case]
    stamps = [s * 1_000_000 for s in options.pop("stamps", range(10))]
    bag = write_bag(tmp_path / "bad", _example_wheels(10), stamps, **options)
    out = tmp_path / "out.csv"
    done = invoke("replay", "--bag", bag, "--out", out)
    assert done.exit_code == 2, done.output
    assert fragment in done.stderr and str(bag) in done.stderr, done.stderr
    assert "Traceback" not in done.output and not out.exists()


@pytest.mark.parametrize("make", ["missing", "empty folder", "text file"])
def test_what_is_not_a_bag_exits_2(tmp_path, make):
    path = tmp_path / "thing"
    if make == "empty folder":
        path.mkdir()
    elif make == "text file":
        path.write_text("t,x\n")
    done = invoke("replay", "--bag", path, "--out", tmp_path / "out.csv")
    assert done.exit_code == 2 and str(path) in done.stderr and "bag" in done.stderr
    assert not (tmp_path / "out.csv").exists()


def test_nonfinite_values_reach_the_controller_when_allowed(tmp_path):
    bag = write_bag(tmp_path / "nan", _example_wheels(10), np.arange(10) * 1_000_000, mutate=_nan_torque)
    result = fgbag.run_bag(fgbag.read_bag(bag, allow_nonfinite=True), fg.load_config())
    assert result["faults"][7] == fg.FAULT_STEER_TORQUE and not result["faults"][:7].any()
    assert result["vx"][7] == 0.0
    with pytest.raises(ReplayError, match="--allow-nonfinite"):
        fgbag.read_bag(bag)


def test_replay_options_are_checked(tmp_path, run):
    assert invoke("replay", "--out", tmp_path / "o.csv").exit_code == 2
    assert invoke("replay", EXAMPLE, "--bag", run["bag"], "--out", tmp_path / "o.csv").exit_code == 2
    done = invoke("replay", "--bag", run["bag"], "--scan-topic", "/laser", "--out", tmp_path / "o.csv")
    assert done.exit_code == 2 and "no topic /laser" in done.stderr
    done = invoke("replay", "--bag", run["bag"], "--out", run["bag"] / "o.csv")
    assert done.exit_code == 2 and "inside the bag" in done.stderr
    assert not (tmp_path / "o.csv").exists() and not (run["bag"] / "o.csv").exists()
    # a configuration other than the run's: replayed, with warnings saying why it differs
    done = invoke("replay", "--bag", run["bag"], "--config", ROOT / "examples" / "default.toml",
                  "--out", tmp_path / "d.csv")
    assert done.exit_code == 0, done.output
    assert "differs from the configuration the run used" in done.stderr
    assert "30 laser scans but shared_control.enabled is false" in done.stderr


# ------------------------------------------------------------------------------- writing


@pytest.mark.parametrize("contents", ["empty", "a file"])
def test_an_existing_bag_folder_is_refused_and_left_alone(tmp_path, contents):
    target = tmp_path / "bag"
    target.mkdir()
    if contents == "a file":
        (target / "keep.txt").write_text("mine")
    for args in (["sim", "push-test"], ["sim", "corridor", "--layout", "1"], ["sim", "path"]):
        done = invoke(*args, "--out", tmp_path / "run", "--bag", target)
        assert done.exit_code == 2 and str(target) in done.stderr and "already exists" in done.stderr
    assert [p.name for p in target.iterdir()] == ([] if contents == "empty" else ["keep.txt"])
    assert contents == "empty" or (target / "keep.txt").read_text() == "mine"
    assert invoke("sim", "corridor", "--all", "--bag", tmp_path / "new").exit_code == 2


def test_a_failed_write_leaves_nothing(tmp_path, monkeypatch):
    from forceguide.sim import SimLoop

    log = SimLoop(laser=True, keep_scans=True).run(0.25)
    assert len(log.scan_t) == 3

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    import forceguide.logs.bag_write as bag_write

    monkeypatch.setattr(bag_write, "_scan_message", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        fgbag.write_sim_bag(log, tmp_path / "bag", fg.load_config(), scenario="test", seed=0)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    fgbag.write_sim_bag(log, tmp_path / "bag", fg.load_config(), scenario="test", seed=0)
    messages, _ = read_topics(tmp_path / "bag")
    assert len(messages["/scan"]) == 3 and "/local_costmap" not in messages  # no shared control
    levels = [m.status[0].level for _, m in messages["/diagnostics"]]
    assert levels == [fgbag.DIAGNOSTIC_OK] * 3


# ------------------------------------------------------------------------- plain functions


def test_diagnostic_summary_levels():
    ok, warn, error = fgbag.DIAGNOSTIC_OK, fgbag.DIAGNOSTIC_WARN, fgbag.DIAGNOSTIC_ERROR
    level, message, values = fgbag.diagnostic_summary(fg.FAULT_DT, 0, 0, 0.05)
    assert level == error and "dt" in message and dict(values)["faults"] == "dt"
    assert fgbag.diagnostic_summary(0, 0, fg.SHARED_BLOCKED, 0.05)[0] == warn
    assert fgbag.diagnostic_summary(0, 0, fg.SHARED_STALE_SCAN, 0.05)[0] == warn
    assert fgbag.diagnostic_summary(0, 0, 0, 0.8, scan_timeout=0.5)[0] == warn
    assert "no laser scan" in fgbag.diagnostic_summary(0, 0, 0, math.inf)[1]
    assert fgbag.diagnostic_summary(0, 0, 0, math.inf, shared_control=False)[0] == ok
    level, message, _ = fgbag.diagnostic_summary(0, fg.STATUS_SATURATED, fg.SHARED_LIMITED, 0.05)
    assert level == ok and "limited by obstacles" in message and "speed limit" in message


@pytest.mark.parametrize("fx, tz", [(1.0, 0.0), (0.4, 1.2), (0.3, -2.0), (-0.2, 0.9), (0.0, 0.0)])
def test_push_path_points_follow_the_core_push_intent(fx, tz):
    params = fg.load_config().to_params().push_intent
    goal = fg.PushIntent(params).compute(fg.Wrench(fx, 0.0, tz))
    points = fgbag.push_path_points(goal.rho, goal.gamma, params.path_spacing)
    assert tuple(points[0]) == (0.0, 0.0)
    np.testing.assert_allclose(points[1:], goal.path.reshape(-1, 2), atol=1e-12)
    if goal.curvature != 0.0:  # a circle through P tangent to x, centre (0, 1/k)
        np.testing.assert_allclose(np.hypot(points[:, 0], points[:, 1] - 1 / goal.curvature),
                                   1 / abs(goal.curvature), rtol=1e-9)


def test_costmap_data_maps_cell_states():
    grid = np.array([[0, 1], [2, 1]], dtype=np.uint8)
    assert fgbag.costmap_data(grid).tolist() == [-1, 0, 100, 0]
