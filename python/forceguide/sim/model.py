"""The simulator's parameters (SimParams, LaserParams), its obstacles, and the platform spec
derived from the controller's own configuration (one source of geometry); the MJCF built from
them is :mod:`.mjcf`'s."""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

__all__ = [
    "BoxObstacle",
    "CylinderObstacle",
    "LaserParams",
    "SimParams",
    "PlatformSpec",
    "platform_spec",
    "expected_c_acc",
    "GROUP_OBSTACLE",
    "GROUP_ROBOT",
    "GROUP_FLOOR",
    "GROUP_TYRE",
]

GROUP_OBSTACLE = 0
GROUP_ROBOT = 1
GROUP_FLOOR = 2
GROUP_TYRE = 3

_BIT_FLOOR = 1
_BIT_OBSTACLE = 2


# --------------------------------------------------------------------------------------------
# Parameters.


@dataclass(frozen=True)
class LaserParams:
    """A forward-facing planar laser; defaults: Hokuyo URG-04LX (the thesis's kind of scanner).

    URG-04LX data sheet: 240 deg field of view in 683 steps (0.352 deg), 100 ms per scan,
    20 mm to 5.6 m, accuracy +-10 mm below 1 m and 1 % beyond.
    """

    fov_deg: float = 240.0        #: field of view, centred on the chassis's +x [deg]
    beams: int = 683              #: number of rays, spread evenly over the field of view
    rate_hz: float = 10.0         #: scans per second
    range_min: float = 0.02       #: [m] nearer returns are reported as range_min
    range_max: float = 5.6        #: [m] no return within it -> a reading just beyond it
    #: report "no return" as +inf (REP-117) instead: the controller then needs
    #: occupancy_map.inf_is_no_return = true (off by default: a blinded laser reports +inf too)
    no_return_inf: bool = False
    noise_std: float = 0.01       #: Gaussian range noise [m]
    noise_rel: float = 0.0        #: extra noise proportional to range [-] (URG: ~0.01 beyond 1 m)
    mount_x: float | None = None  #: [m] from P; None -> 2 cm ahead of the chassis's front face
    mount_z: float = 0.30         #: [m] above the floor (above the chassis top, below obstacle tops)
    see_floor: bool = False       #: rays also hit the floor plane (a pitched scanner would)

    def validate(self) -> None:
        _require(0.0 < self.fov_deg <= 360.0, "LaserParams.fov_deg", "in (0, 360]", self.fov_deg)
        _require(self.beams >= 1, "LaserParams.beams", ">= 1", self.beams)
        _require(self.rate_hz > 0.0, "LaserParams.rate_hz", "> 0", self.rate_hz)
        _require(0.0 <= self.range_min < self.range_max, "LaserParams.range_min",
                 "in [0, range_max)", self.range_min)
        _require(self.noise_std >= 0.0, "LaserParams.noise_std", ">= 0", self.noise_std)
        _require(self.noise_rel >= 0.0, "LaserParams.noise_rel", ">= 0", self.noise_rel)
        _require(self.mount_z > 0.0, "LaserParams.mount_z", "> 0", self.mount_z)


@dataclass(frozen=True)
class SimParams:
    """Simulator-only parameters; the geometry and the DEA's K, D come from the Config.

    Every default is "chosen" (the thesis does not give it) unless its comment says otherwise.
    """

    # --- integration
    #: physics step [s]. 1 ms = one step per 1 kHz control tick. The stiffest parts are the
    #: servos, which the "discrete" integrator treats implicitly (DEA spring K and damper D,
    #: propulsion kv); even explicitly the DEA spring would give omega_n * h = 0.18 (omega_n =
    #: sqrt(K / I_steer) = sqrt(800 / 0.0253) = 178 rad/s), well inside the stable range, and the
    #: contacts' default time constant (20 ms) is 20 steps. 0.5 ms gives the same statics (tests).
    timestep: float = 1e-3
    #: MuJoCo integrator. "discrete" (MuJoCo >= 3.13) solves the contacts in the same metric
    #: M + hD as the implicit damping of the servos. With "implicitfast" the contact solver
    #: sees the propulsion servo's kv as an explicit force on a 0.007 kg m^2 wheel (kv h / I = 7)
    #: and over-corrects: while a wheel steers, its tyre slides at 3 cm/s under a friction force
    #: pointing *along* the slip, and the DEA reads 10 N m instead of 0.3 N m.
    integrator: str = "discrete"
    #: friction cone and impratio. Where a push could be carried either by the propulsion
    #: (rolling direction) or by tyre friction (along the axle), the split is statically
    #: indeterminate and follows the two paths' compliances: here, the velocity servo's creep
    #: (1/kv) against MuJoCo's soft-friction creep, which impratio stiffens. Measured at rest
    #: (20 N at the handle, kv = 50): elliptic/impratio 1 -> in Mode 3 34 % of a forward push
    #: reaches the rolling forces (so 34 % of it is sensed: the thesis's "biased low" Mode 3),
    #: a torque with parallel wheels 54 %, and front wheels (loaded by the push's pitch moment)
    #: carry 11 % more rolling force than the rear ones; impratio 10 -> 9 %, 17 %, 2.5 %
    #: (grippy tyres, Mode 3 almost blind); the pyramidal cone -> 40 %, 61 %, 15 %. A real wheel
    #: (tyre lateral stiffness against DEA + drive stiffness in series, ~50-100 kN/m each)
    #: suggests a third to a half: elliptic with impratio 1.
    cone: str = "elliptic"
    impratio: float = 1.0
    # --- masses and inertias
    chassis_mass: float = 30.5        #: chassis + payload [kg] (see the module docstring)
    steer_mass: float = 0.5           #: each steering body (fork), its CoM on the axis [kg]
    wheel_mass: float = 1.5           #: each wheel with its hub motor, at the wheel centre [kg]
    #: rotor inertia of each DEA reflected on the steering axis [kg m^2]. Sets, with the wheel's
    #: own (1.5 kg at L_arm: 0.0122 + 0.0026) and the fork's (0.0005), I_steer = 0.0253 kg m^2
    #: about the axis: a lifted wheel's DEA rings at 28 Hz. On the floor the steering is tied
    #: to the wheel's rolling, and the mode that matters is the chassis on its four DEA springs
    #: (K / L_arm^2 = 98 kN/m each along the rolling direction): ~10-17 Hz, lightly damped.
    steer_armature: float = 0.01
    #: propulsion rotor inertia reflected on the wheel [kg m^2]: adds 4*0.002/R^2 = 1.25 kg of
    #: apparent mass in translation.
    spin_armature: float = 0.002
    # --- chassis shape (a square box above the wheels)
    chassis_half_x: float = 0.25      #: [m] half length (the steering axes are at +-0.177 m)
    chassis_half_y: float = 0.25      #: [m] half width
    chassis_bottom: float = 0.18      #: [m] above the floor: clear of the 0.16 m wheel tops
    chassis_top: float = 0.28         #: [m] above the floor
    chassis_com_height: float = 0.25  #: [m] above the floor (payload on top)
    wheel_width: float = 0.04         #: [m] the wheel cylinder's width (obstacles, pictures)
    handle_height: float = 0.85       #: [m] top of the handle pole at P: the default push point
    handle_radius: float = 0.015      #: [m]
    # --- DEA (steering): X/F = 1/(D s + K) with K, D from the config's [dea] section
    #: actuator torque limit [N m]: the TRT-500 torque sensor's full scale (500 in lb = 56.5 N m)
    dea_torque_limit: float = 56.5
    #: the steering set point moves toward the commanded angle along a trapezoidal profile:
    #: speed <= steer_rate_limit [rad/s], acceleration <= steer_accel_limit [rad/s^2] (the DEA's
    #: motor; a step of the set point would make a K*error torque spike, and a speed step a
    #: step of the wheel's coupled rolling, see steer_coupling_compensation). The thesis gives
    #: neither; 2 rad/s and 10 rad/s^2 turn a wheel by 45 deg in 0.6 s.
    steer_rate_limit: float = 2.0
    steer_accel_limit: float = 10.0
    # --- propulsion: backdrivable velocity servo tau = kv (w_ref - w), |tau| <= limit
    #: [N m s/rad] holds a 30 N push on four wheels (0.6 N m each) with a creep of
    #: 0.6 / 50 * R = 1 mm/s; integrated implicitly.
    propulsion_kv: float = 50.0
    propulsion_torque_limit: float = 10.0  #: [N m] per wheel (125 N at the contact)
    #: [s] time constant of a first-order lag on every wheel set point -- wheel speeds and,
    #: equally, the steering targets fed to the DEA profile, so that the lagged set points stay
    #: kinematically consistent (a lag on the speeds alone makes the wheels fight in every
    #: turn: 0.4 N m on each DEA, an estimated 4.6 N m of torque, while yawing at 0.26 rad/s^2).
    #: It models the motion controller's set-point smoothing and the drive's velocity loop
    #: (1.6 Hz of bandwidth), and it matters: the closed loop Controller -> wheel speeds ->
    #: inertial ground forces -> DEA torques -> estimate is only as good as eq. 4.3's
    #: compensation, which subtracts C_acc * (filtered wheel acceleration) while the torque
    #: arrives through the DEA's spring (the chassis lags the wheels by ~4 ms, then rings at
    #: ~10 Hz): the residual is 12 % of the 38.5 kg inertial force at 5 Hz, 44 % at 10 Hz,
    #: against a virtual mass M_TTF of 10 kg. Measured (10 N push, thesis parameters): 0 s (the
    #: servo sees the Controller's command directly) and 20-30 ms oscillate at ~10-15 Hz with
    #: the estimate swinging by +-1000 N; 50 ms is stable only with the 1 ms step (numerical
    #: damping: at 0.5 and 0.25 ms it limit-cycles at 2 Hz, +-80 N); 100 and 200 ms are stable
    #: at 1, 0.5 and 0.25 ms (0.335 m/s = F/D_TTF with D_TTF = 30; 0.5 m/s = v_max with 9).
    #: 0 by default: the core's MotionControl smooths the speed along the ICR itself (the same
    #: 100 ms), before the ICR gives the wheels' set points; a lag here, on each wheel's own set
    #: points, would make them inconsistent with each other whenever the ICR moves (the
    #: velocity servo's kv turns 0.01 rad/s of mismatch into 6 N of fight).
    setpoint_time_constant: float = 0.0
    #: [m/s] the wheel speed set point is limited to this at the contact (thesis: 1.47 m/s)
    propulsion_speed_limit: float = 1.47
    #: add the rolling the steering rotation itself causes: turning a wheel about A_i moves its
    #: contact B_i by -arm_side*L_arm*beta_dot along u, so the drive adds
    #: -arm_side*L_arm*ref_dot/R to its speed set point, ref_dot being the rate of the DEA's own
    #: (rate-limited) set point -- a feedforward, as a motion controller of offset wheels does.
    #: Without it the propulsion servo brakes every commanded steering motion and the DEA reads
    #: the braking force (kv*(L_arm/R)^2 = 64 N m s/rad times the steering rate). It must not
    #: use the measured beta_dot: that feedback cancels the rolling damping of the steering with
    #: a one-step delay and is unstable.
    steer_coupling_compensation: bool = True
    # --- floor
    floor_friction: float = 1.0       #: sliding friction coefficient tyre/floor [-]
    obstacle_friction: float = 0.5    #: sliding friction robot/obstacle [-]
    # --- torque sensor (the DEA reading = actuator torque + bias + noise)
    torque_noise_std: float = 0.02    #: [N m] white Gaussian noise on each steering torque
    torque_bias: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  #: [N m] per wheel
    # --- encoders (noise-free by default: a 0.2 deg encoder and a clean tachometer)
    angle_noise_std: float = 0.0      #: [rad] white Gaussian noise on each steering angle
    speed_noise_std: float = 0.0      #: [rad/s] white Gaussian noise on each wheel speed
    # --- laser
    laser: LaserParams = field(default_factory=LaserParams)

    #: The encoder noises the controller must ride out (issue 11: no motion without a push up
    #: to these): ``--sensor-noise`` on the scenarios that take it.
    SENSOR_NOISE = (("angle_noise_std", 1e-3), ("speed_noise_std", 0.05))

    def with_sensor_noise(self) -> "SimParams":
        """These parameters with the encoder noises of :attr:`SENSOR_NOISE`."""
        return replace(self, **dict(self.SENSOR_NOISE))

    def validate(self) -> None:
        _require(self.timestep > 0.0 and self.timestep <= 5e-3, "SimParams.timestep",
                 "in (0, 5 ms]", self.timestep)
        for name in ("chassis_mass", "steer_mass", "wheel_mass", "chassis_half_x",
                     "chassis_half_y", "wheel_width", "handle_radius", "dea_torque_limit",
                     "steer_rate_limit", "steer_accel_limit", "propulsion_kv", "propulsion_torque_limit",
                     "propulsion_speed_limit"):
            value = getattr(self, name)
            _require(value > 0.0, f"SimParams.{name}", "> 0", value)
        for name in ("steer_armature", "spin_armature", "floor_friction", "obstacle_friction",
                     "torque_noise_std", "setpoint_time_constant", "angle_noise_std",
                     "speed_noise_std"):
            value = getattr(self, name)
            _require(value >= 0.0, f"SimParams.{name}", ">= 0", value)
        _require(self.integrator in ("discrete", "implicitfast", "implicit"), "SimParams.integrator",
                 "'discrete', 'implicitfast' or 'implicit'", self.integrator)
        _require(self.cone in ("elliptic", "pyramidal"), "SimParams.cone",
                 "'elliptic' or 'pyramidal'", self.cone)
        _require(self.impratio >= 1.0, "SimParams.impratio", ">= 1", self.impratio)
        _require(len(self.torque_bias) == 4, "SimParams.torque_bias", "4 values", self.torque_bias)
        _require(self.chassis_bottom < self.chassis_top, "SimParams.chassis_bottom",
                 "below chassis_top", self.chassis_bottom)
        _require(self.handle_height > self.chassis_top, "SimParams.handle_height",
                 "above chassis_top", self.handle_height)
        self.laser.validate()

    def with_laser(self, **changes: Any) -> "SimParams":
        """A copy with some laser parameters changed."""
        return replace(self, laser=replace(self.laser, **changes))


def _require(ok: bool, name: str, expected: str, value: Any) -> None:
    if not ok:
        raise ValueError(f"{name} must be {expected}, got {value!r}")


@dataclass(frozen=True)
class BoxObstacle:
    """A static box standing on the floor. ``center`` (x, y) in the world [m]; ``size`` the full
    (length along its x, width along its y, height) [m]; ``yaw`` [rad]."""

    center: tuple[float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0
    name: str | None = None


@dataclass(frozen=True)
class CylinderObstacle:
    """A static vertical cylinder standing on the floor [m]."""

    center: tuple[float, float]
    radius: float
    height: float
    name: str | None = None


Obstacle = BoxObstacle | CylinderObstacle


# --------------------------------------------------------------------------------------------
# The platform's description, resolved from the configuration.


@dataclass(frozen=True)
class WheelSpec:
    axis: tuple[float, float]  #: A_i in the robot frame [m]
    arm: float                 #: L_arm [m]
    arm_side: float            #: +1 / -1
    steer_min: float           #: [rad]
    steer_max: float           #: [rad]


@dataclass(frozen=True)
class PlatformSpec:
    """Everything the MJCF is generated from: the controller's geometry, the DEA, SimParams."""

    wheels: tuple[WheelSpec, WheelSpec, WheelSpec, WheelSpec]
    wheel_radius: float
    dea_k: float   #: DEA stiffness K [N m/rad]
    dea_d: float   #: DEA damping D [N m s/rad]
    sim: SimParams

    @property
    def total_mass(self) -> float:
        s = self.sim
        return s.chassis_mass + 4 * (s.steer_mass + s.wheel_mass)


def expected_c_acc(spec: PlatformSpec) -> float:
    """C_acc of eq. 4.3 this model produces: L_arm * R * (m_total/4 - m_wheel) (module docstring)."""
    arm = spec.wheels[0].arm
    return arm * spec.wheel_radius * (spec.total_mass / 4.0 - spec.sim.wheel_mass)


def platform_spec(config: Any = None, sim: SimParams | None = None) -> PlatformSpec:
    """Resolve a config (``forceguide.Config``, ``ControllerParams`` or None for the defaults)
    into the platform description. A ``ControllerParams`` carries no DEA section: D = 1, K = 800
    (table 4.2) are used with it."""
    from forceguide import _core

    sim = sim or SimParams()
    sim.validate()
    dea_d, dea_k = 1.0, 800.0
    if config is None:
        try:
            from forceguide.config import load_config
        except ImportError:  # pragma: no cover - config.py not there
            config = _core.ControllerParams()
        else:
            config = load_config()
    if isinstance(config, _core.ControllerParams):
        params = config
    else:
        params = config.to_params()
        dea = config.to_dict().get("dea", {})
        dea_d, dea_k = float(dea.get("d", dea_d)), float(dea.get("k", dea_k))
    g = params.geometry
    wheels = tuple(WheelSpec((w.axis_x, w.axis_y), w.arm, w.arm_side, w.steer_min, w.steer_max)
                   for w in g.wheels)
    return PlatformSpec(wheels=wheels, wheel_radius=g.wheel_radius, dea_k=dea_k, dea_d=dea_d,
                        sim=sim)
