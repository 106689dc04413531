"""The topic contract (forceguide.contract) is the one the docs state: every topic of docs/bags.md
and docs/ros.md is the contract's, with its type, and every contract topic is documented where
it is used (bags: docs/bags.md; the live graph: docs/ros.md)."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from forceguide import bag as fgbag
from forceguide import contract

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _table_rows(text: str) -> dict[str, str]:
    """`/topic` (and `/a`, `/b` rows) -> the type column, of every markdown table row."""
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 2 or not cells[0].startswith("`/"):
            continue
        names = re.findall(r"`(/[a-z_]+)`", cells[0])
        types = [t.strip() for t in cells[1].split(",")]
        for i, name in enumerate(names):
            rows[name] = types[min(i, len(types) - 1)]
    return rows


def _short(msgtype: str) -> str:
    package, _, name = msgtype.split("/")
    return f"{package}/{name}"


def test_docs_bags_table_is_the_contracts_bag_topics():
    rows = _table_rows((DOCS / "bags.md").read_text(encoding="utf-8"))
    assert rows == {path: _short(t) for path, (t, _) in contract.BAG_TOPICS.items()}


def test_docs_ros_table_has_every_live_topic_with_its_type():
    rows = _table_rows((DOCS / "ros.md").read_text(encoding="utf-8"))
    live = {t.path: _short(t.type) for t in contract.TOPICS if t.live is not None}
    assert {p: rows.get(p) for p in live} == live
    assert set(rows) <= {t.path for t in contract.TOPICS}  # nothing documented outside it


def test_bag_module_keeps_the_contracts_names():
    assert fgbag.TOPICS == contract.BAG_TOPICS and fgbag.JOINT_NAMES == contract.JOINT_NAMES
    assert fgbag.diagnostic_summary is contract.diagnostic_summary
    assert contract.topic("joint_states").path == "/joint_states"
    assert contract.topic("local_costmap").qos == "latched"


def test_an_unknown_topic_is_named():
    import pytest

    with pytest.raises(KeyError, match="no topic 'joint_state'"):
        contract.topic("joint_state")


def test_wheel_commands_carry_nan_where_nothing_is_commanded():
    """Live /wheel_commands as in the bags: steer_i position and wheel_i velocity, the rest NaN."""
    from types import SimpleNamespace

    from forceguide.ros.messages import fill_wheel_commands

    msg = SimpleNamespace(position=None, velocity=None)
    wheels = SimpleNamespace(steer_angle=np.arange(4.0), wheel_speed=np.arange(4.0) + 10.0)
    fill_wheel_commands(msg, wheels)
    assert msg.position[:4] == [0.0, 1.0, 2.0, 3.0] and all(map(math.isnan, msg.position[4:]))
    assert all(map(math.isnan, msg.velocity[:4])) and msg.velocity[4:] == [10.0, 11.0, 12.0, 13.0]
