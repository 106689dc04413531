"""AZIMUT-3 in MuJoCo, in closed loop with the force-guidance Controller (issue 3).

- :mod:`.model`: the MJCF, generated from the controller's configuration (geometry, DEA K and D)
  and :class:`SimParams` (masses, inertias, servos, laser, timestep -- each default explained);
- :mod:`.platform`: :class:`Platform` -- MjModel/MjData, the sensor ``Frame``, the
  ``WheelCommand``, the person's :class:`Push` and its ground-truth wrench at P, pose, contacts;
- :mod:`.lidar`: :class:`Laser`, a planar scanner cast with ``mj_multiRay``;
- :mod:`.loop`: :class:`SimLoop`, the closed loop at the sensors' rates, logging numpy arrays.

Requires the ``mujoco`` package (imported when a model is built, not at this import).
"""
from __future__ import annotations

from .lidar import Laser
from .loop import ConstantPush, SimLog, SimLoop
from .mjcf import build_mjcf, build_model, corridor_walls
from .model import (BoxObstacle, CylinderObstacle, LaserParams, PlatformSpec, SimParams, expected_c_acc,
                    platform_spec)
from .platform import Contact, Platform, Push
from .speed import measure_speed

__all__ = [
    "BoxObstacle", "Contact", "ConstantPush", "CylinderObstacle", "Laser", "LaserParams",
    "Platform", "PlatformSpec", "Push", "SimLog", "SimLoop", "SimParams", "build_mjcf",
    "build_model", "corridor_walls", "expected_c_acc", "measure_speed", "platform_spec",
]
