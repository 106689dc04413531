"""What the bag writer, the reader and the replay share: the bags' format constants, the
error, the typestore, and the plain helpers the live ROS nodes reuse (the topic contract itself
is :mod:`forceguide.contract`'s)."""
from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from forceguide.contract import BAG_TOPICS, LIVE_ONLY_TOPICS

# The contract (topics, joints, frames, diagnostics) is forceguide.contract's; the names below
# are kept for the users of this module.
TOPICS = BAG_TOPICS
LIVE_TOPICS = LIVE_ONLY_TOPICS
GOAL_RATE_HZ = 50.0
ODOM_RATE_HZ = 100.0
DIAGNOSTICS_RATE_HZ = 10.0
CUSTOM_PREFIX = "forceguide."
FORMAT_VERSION = "1"

_JOINT_STATE = "sensor_msgs/msg/JointState"
_LASER_SCAN = "sensor_msgs/msg/LaserScan"
_NS = 1_000_000_000


class BagError(ValueError):
    """A bag that cannot be written (an existing folder, an unsuitable run); names the path."""


# --------------------------------------------------------------------------------------------
# Plain functions, shared with the live ROS nodes (diagnostic_summary is the contract's).


def push_path_points(rho: float, gamma: float, spacing: float) -> np.ndarray:
    """The path of a push goal (rho [m], gamma [rad]) as the core's PushIntent draws it: P, then
    points every ``spacing`` [m] along the arc through P tangent to x and through the goal,
    the last one the goal (rho cos gamma, rho sin gamma). (n, 2) [m], robot frame; only P for
    a zero goal, empty for a non-finite one."""
    from forceguide import _core

    rho, gamma = float(rho), float(gamma)
    if not (math.isfinite(rho) and math.isfinite(gamma)):
        return np.zeros((0, 2))
    ratio = 1.0 if abs(gamma) < 1e-8 else gamma / math.sin(gamma)
    arc_length = abs(rho) * ratio
    points = [(0.0, 0.0)]
    if arc_length >= 1e-9 * spacing:
        curvature = 0.0 if rho == 0.0 else 2.0 * math.sin(gamma) / rho
        step = -spacing if rho < 0.0 else spacing
        count = min(max(math.ceil(arc_length / spacing - 1e-9), 1), 128)
        for j in range(1, count):
            p = _core.arc_point(curvature, j * step)
            points.append((p.x, p.y))
        points.append((rho * math.cos(gamma), rho * math.sin(gamma)))
    return np.asarray(points, dtype=float)


def costmap_data(grid: np.ndarray) -> np.ndarray:
    """OccupancyMap.grid ((n, n) [iy, ix]: 0 unknown, 1 free, 2 occupied) as the int8 data of a
    nav_msgs/OccupancyGrid (row-major from the origin cell: -1 unknown, 0 free, 100 occupied)."""
    table = np.array([-1, 0, 100], dtype=np.int8)
    return table[np.asarray(grid, dtype=np.uint8).ravel()]


def config_toml(config, overrides: Mapping[str, Any] | None = None) -> str:
    """The whole configuration as TOML text (every key, floats exactly), ``overrides``
    ({"section.key": value}) applied: loads_config() of it gives the same Config."""
    from forceguide.config import _toml_value

    overrides = dict(overrides or {})
    lines = ["# forceguide configuration of a logged run (every key)"]
    for section, values in config.to_dict().items():
        lines += ["", f"[{section}]"]
        for key, value in values.items():
            value = overrides.pop(f"{section}.{key}", value)
            lines.append(f"{key} = {_toml_value(value)}")
    if overrides:
        raise KeyError(f"unknown configuration key(s) {sorted(overrides)}")
    return "\n".join(lines) + "\n"


@lru_cache(maxsize=1)
def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_KILTED)


def check_bag_target(path: str | Path) -> Path:
    """The bag folder to write: BagError if anything exists there (a bag is never overwritten)."""
    path = Path(path)
    if path.exists() or path.is_symlink():
        raise BagError(f"{path}: already exists; a bag is written into a new folder only "
                       "(remove it or choose another --bag)")
    return path
