"""``forceguide ros record``: live topics into a rosbag2 in MCAP storage.

rclpy hands each message over serialized (CDR, ``raw=True``) and the ``rosbags`` writer stores
those bytes as they are, with the ROS 2 Kilted definitions of their types; so the bag is exactly
what went over DDS, opens in ``ros2 bag`` and Foxglove, and replays with
``forceguide replay --bag``. The bag is written into a temporary folder beside the target and
renamed into place when recording ends (Ctrl-C, SIGTERM or ``--duration``): an interrupted
recorder never leaves a half-written bag under the requested name.
"""
from __future__ import annotations

import importlib
import shutil
import tempfile
import threading
import time
from pathlib import Path
from typing import Callable, Iterable

from . import init, stop_on_signals
from .launch import _spin

__all__ = ["record", "message_class"]


def message_class(msgtype: str):
    """The rclpy class of "pkg/msg/Name"."""
    package, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def _contract_topics(cmd_vel_stamped: bool = False) -> dict[str, str]:
    from forceguide.contract import TOPICS, live_type

    out = {}
    for topic, msgtype in ((t.path, live_type(t.name, cmd_vel_stamped=cmd_vel_stamped)) for t in TOPICS):
        try:
            message_class(msgtype)
        except (ImportError, AttributeError):
            continue  # e.g. tf2_msgs: not among the ROS 2 wheels installed
        out[topic] = msgtype
    return out


def record(bag_dir: str | Path, topics: Iterable[str] | None = None, *, config=None,
           allow_network: bool = False, duration: float | None = None,
           announce: Callable[[str], None] = print, domain_id: int | None = None) -> dict[str, int]:
    """Record ``topics`` (default: the contract's) until stopped; returns the message counts.

    ``config``: the configuration the graph runs (default: ``forceguide ros up``'s), stored in
    the bag's custom_data so that ``forceguide replay --bag`` replays with it."""
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosbags.rosbag2 import StoragePlugin, Writer

    from forceguide.logs.bag_common import CUSTOM_PREFIX, _typestore, check_bag_target, config_toml

    from .launch import resolve_config

    target = check_bag_target(bag_dir)
    if config is None:
        config = resolve_config(None, None)
    contract = _contract_topics(bool(config.ros.cmd_vel_stamped))
    wanted = list(topics) if topics else list(contract)
    unknown = [t for t in wanted if t not in contract]
    if unknown:
        raise ValueError(f"cannot record {', '.join(unknown)}: not a topic of the contract "
                         f"({', '.join(contract)})")
    context = init([], allow_network=allow_network, domain_id=domain_id)
    stop = threading.Event()
    restore_signals = stop_on_signals(stop.set)
    # under the graph's namespace (the topics are subscribed relative); the bag keeps the
    # contract's names, so that a replay takes it as any other
    node = Node("forceguide_recorder", context=context, namespace=config.ros.namespace or None)
    store = _typestore()
    tmp_parent = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    tmp = tmp_parent / target.name
    writer = Writer(tmp, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_custom_data(CUSTOM_PREFIX + "config_toml", config_toml(config))
    writer.set_custom_data(CUSTOM_PREFIX + "scenario", "ros record")
    writer.open()
    counts = {t: 0 for t in wanted}
    # best effort receives from reliable and best-effort publishers alike
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
    for topic in wanted:
        connection = writer.add_connection(topic, contract[topic], typestore=store)

        def on_message(data: bytes, connection=connection, topic=topic) -> None:
            writer.write(connection, time.time_ns(), data)
            counts[topic] += 1

        node.create_subscription(message_class(contract[topic]), topic[1:], on_message, qos, raw=True)
    announce(f"forceguide ros record: {len(wanted)} topics into {target} (MCAP); Ctrl-C stops")
    try:
        _spin(context, [node], stop, duration)
    finally:
        restore_signals()
        node.destroy_node()
        context.try_shutdown()
        writer.close()
        tmp.rename(target)
        shutil.rmtree(tmp_parent, ignore_errors=True)
    announce(f"forceguide ros record: {sum(counts.values())} messages, "
             + ", ".join(f"{t} {n}" for t, n in counts.items()))
    return counts
