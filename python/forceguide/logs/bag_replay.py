"""Replaying a bag's recording through the controller, with the live graph's scan timing, into
the CSV replay's output."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from forceguide.replay import ReplayError, ReplaySummary, check_output, save_result, summarise

from .bag_read import BagRecording, read_bag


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
    """Run the controller over a recording as the ROS graph runs it, through the same
    :class:`forceguide.EventDriver`: every scan before the first joint state stamped at least
    ``ros.scan_delay`` later (or where /scan_applied says the graph applied it), a restart from
    rest after a silence longer than ``ros.joint_states_timeout`` (here between stamps), dt the
    stamps' step. Returns the dict of ``Controller.run`` (the keys write_columns takes), t
    counted from the first stamp."""
    import forceguide as fg

    controller = fg.Controller(config)
    driver = fg.EventDriver(controller, config)
    stamps = recording.stamps
    n = len(stamps)
    frame = fg.Frame()
    torque_view, angle_view, speed_view = frame.steer_torque, frame.steer_angle, frame.wheel_speed
    scan_stamps, scans = recording.scan_stamps, recording.scans
    push_scan, joint_state = driver.push_scan, driver.joint_state
    rows = np.empty((n, len(_SCALARS) + 4 * len(_WHEELS)))
    # each scan's slot: where the live graph recorded applying it, or its stamp + ros.scan_delay
    # (the graph's rule); handed over in slot order, as the graph's queue received them
    if recording.scan_applied_at is not None:
        order = [i for i in np.argsort(recording.scan_applied_at, kind="stable")
                 if recording.scan_applied_at[i] >= 0]  # -1: the graph never applied it
        slots = [int(recording.scan_applied_at[i]) for i in order]
    else:
        order = list(range(len(scans)))
        slots = [driver.slot(int(s)) for s in scan_stamps]
    j, m = 0, len(order)
    refs = None
    for k in range(n):
        stamp = int(stamps[k])
        while j < m and slots[j] <= stamp:
            push_scan(int(scan_stamps[order[j]]), slots[j], *scans[order[j]])
            j += 1
        torque_view[:] = recording.steer_torque[k]
        angle_view[:] = recording.steer_angle[k]
        speed_view[:] = recording.wheel_speed[k]
        gap = (stamp - int(stamps[k - 1])) / 1e9 if k else math.inf
        cmd = joint_state(stamp, frame, gap)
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
