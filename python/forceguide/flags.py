"""The names of the Command's flag bits: the one table the diagnostics, bags, the demo and the
experiments read (the bits themselves are the core's, ``forceguide._core``)."""
from __future__ import annotations

from . import _core

__all__ = ["FAULT_NAMES", "STATUS_NAMES", "SHARED_NAMES", "LASER_FAULTS", "JOINT_FAULTS", "names_of"]

#: Command.faults: what was wrong, named after the sensor or input
FAULT_NAMES: tuple[tuple[int, str], ...] = (
    (_core.FAULT_STEER_TORQUE, "steer_torque"),
    (_core.FAULT_STEER_ANGLE, "steer_angle"),
    (_core.FAULT_WHEEL_SPEED, "wheel_speed"),
    (_core.FAULT_DT, "dt"),
    (_core.FAULT_WRENCH, "wrench"),
    (_core.FAULT_STEER_TORQUE_IMPLAUSIBLE, "steer_torque_implausible"),
    (_core.FAULT_STEER_ANGLE_IMPLAUSIBLE, "steer_angle_implausible"),
    (_core.FAULT_WHEEL_SPEED_IMPLAUSIBLE, "wheel_speed_implausible"),
    (_core.FAULT_ODOMETRY, "odometry"),
    (_core.FAULT_STEER_TRACKING, "steer_tracking"),
    (_core.FAULT_LATCHED, "latched"),
    (_core.FAULT_LASER, "laser"),
    (_core.FAULT_TWIST, "twist"),
    (_core.FAULT_STEER_TORQUE_STUCK, "steer_torque_stuck"),
    (_core.FAULT_STEER_TORQUE_RESIDUAL, "steer_torque_residual"),
)
#: Command.status
STATUS_NAMES: tuple[tuple[int, str], ...] = (
    (_core.STATUS_STANDSTILL, "standstill"),
    (_core.STATUS_ALIGNING, "aligning"),
    (_core.STATUS_SATURATED, "saturated"),
    (_core.STATUS_STEERING, "steering"),
    (_core.STATUS_RECONFIGURING, "reconfiguring"),
    (_core.STATUS_ICR_LIMITED, "icr_limited"),
)
#: Command.shared
SHARED_NAMES: tuple[tuple[int, str], ...] = (
    (_core.SHARED_PLANNER, "planner"),
    (_core.SHARED_LIMITED, "limited"),
    (_core.SHARED_BLOCKED, "blocked"),
    (_core.SHARED_STALE_SCAN, "stale_scan"),
)
#: the faults of the laser scan; every other fault is of the joint states (or dt, a wrench)
LASER_FAULTS = _core.FAULT_LASER
JOINT_FAULTS = ~LASER_FAULTS & 0xFFFFFFFF


def names_of(bits: int, table: tuple[tuple[int, str], ...] = FAULT_NAMES) -> list[str]:
    """The names of the bits set in ``bits``, in the table's order."""
    return [name for bit, name in table if int(bits) & bit]
