"""Reading the wheel states and scans of any rosbag2 (MCAP or sqlite3, the simulator's or a real
robot's): joints found by name, in header-stamp order, every value checked."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from forceguide.contract import JOINT_NAMES, STEER_JOINTS, WHEEL_JOINTS
from forceguide.replay import ReplayError


from .bag_common import CUSTOM_PREFIX, _JOINT_STATE, _LASER_SCAN, _NS, _typestore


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
