"""forceguide: push a mobile robot anywhere on its body; it moves where you mean, safely.

The algorithms live in the C++ core (``forceguide._core``); this package adds configuration,
replay, plots and the ``forceguide`` command. Units are SI, angles in radians, frames REP-103.
"""
from __future__ import annotations

from . import _core
from ._core import (  # noqa: F401  (re-exported API)
    AXIS_FX,
    AXIS_FY,
    AXIS_TZ,
    FAULT_DT,
    FAULT_LASER,
    FAULT_LATCHED,
    FAULT_ODOMETRY,
    FAULT_STEER_ANGLE,
    FAULT_STEER_ANGLE_IMPLAUSIBLE,
    FAULT_STEER_TORQUE,
    FAULT_STEER_TORQUE_IMPLAUSIBLE,
    FAULT_STEER_TORQUE_RESIDUAL,
    FAULT_STEER_TORQUE_STUCK,
    FAULT_STEER_TRACKING,
    FAULT_TWIST,
    FAULT_WHEEL_SPEED,
    FAULT_WHEEL_SPEED_IMPLAUSIBLE,
    FAULT_WRENCH,
    NUM_WHEELS,
    STATUS_ALIGNING,
    STATUS_SATURATED,
    STATUS_STANDSTILL,
    STATUS_ICR_LIMITED,
    STATUS_RECONFIGURING,
    STATUS_STEERING,
    SHARED_BLOCKED,
    SHARED_LIMITED,
    SHARED_PLANNER,
    SHARED_STALE_SCAN,
    Biquad,
    CellState,
    LocalPlanner,
    LocalPlannerParams,
    OccupancyMap,
    OccupancyMapParams,
    Plan,
    ScanStats,
    SharedControlParams,
    Footprint,
    Pose,
    robot_footprint,
    BiquadCoefficients,
    Command,
    AppliedScan,
    ControllerOptions,
    ControllerParams,
    ControllerState,
    EventDriverParams,
    EventDriverState,
    FilterKind,
    Frame,
    Geometry,
    Icr,
    InputMonitorParams,
    Kinematics,
    KinematicsParams,
    Mode,
    ModeSelector,
    ModeSelectorParams,
    MotionAssistance,
    MotionAssistanceParams,
    MotionControlParams,
    PushGoal,
    PushIntent,
    PushIntentParams,
    Supervisor,
    SupervisorParams,
    Twist,
    Vec2,
    WheelCommand,
    WheelGeometry,
    Wrench,
    WrenchEstimate,
    WrenchEstimator,
    statics_matrix,
    push_statics_matrix,
    WrenchEstimatorParams,
    arc_point,
    azimut3_geometry,
    design_butter_lowpass,
    design_cheby1_lowpass,
    icr_from_twist,
    square_geometry,
    twist_from_icr,
    wrench_from_steer_torques,
)
from .config import WHEEL_NAMES, Config, ConfigError, load_config  # noqa: F401

__version__ = "0.1.0"


class Controller(_core.Controller):
    """The force-guidance controller: ``step(frame, dt) -> Command``.

    ``config`` is a :class:`Config` (from :func:`load_config`), a ``ControllerParams``, or None
    for the thesis defaults (table 4.2).
    """

    def __init__(self, config: Config | ControllerParams | None = None):
        if config is None:
            config = load_config()
        params = config.to_params() if isinstance(config, Config) else config
        super().__init__(params)


class EventDriver(_core.EventDriver):
    """The one policy by which stamped scans and joint states reach ``controller``
    (core/include/forceguide/event_driver.hpp), as the live ROS graph and a bag's replay drive
    it: its scan delay, silence and nominal dt from ``config`` (``ros.scan_delay``,
    ``ros.joint_states_timeout``, 1 / ``estimator.sample_rate_hz``; None: the defaults)."""

    def __init__(self, controller: _core.Controller, config: Config | None = None):
        if config is None:
            config = load_config()
        params = EventDriverParams()
        params.scan_delay = float(config.ros.scan_delay)
        params.silence = float(config.ros.joint_states_timeout)
        params.nominal_dt = 1.0 / float(config.estimator.sample_rate_hz)
        super().__init__(controller, params)
