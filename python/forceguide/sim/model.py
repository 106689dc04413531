"""MJCF of AZIMUT-3 generated from the controller's own configuration.

The geometry (steering axes A_i, contact offsets, wheel radius, steering ranges) comes from
``Config.to_params().geometry`` -- the very object the estimator and the kinematics use -- and
the DEA's stiffness K and damping D from the ``[dea]`` section, so the simulated platform and the
controller can never disagree. Everything the thesis does not give (masses, inertias, chassis
size, gains of the propulsion servo, the laser's mounting) lives in :class:`SimParams`, with the
reason for each default.

Frames (REP-103, as the core): the chassis body's origin is P, x forward, y left, z up, at the
height of the wheel axles (``wheel_radius`` above the floor). Wheel order 0 front-left,
1 rear-left, 2 rear-right, 3 front-right. For each wheel i::

    chassis --(hinge "steer{i}", axis +z through A_i, range [steer_min, steer_max])--> steer{i}
    steer{i} --(hinge "spin{i}", axis +y of the steering body = the axle)---------> wheel{i}

The steering angle beta = the hinge's qpos is the rolling direction u = (cos b, sin b) from +x;
the wheel centre sits at (0, arm_side*arm, 0) in the steering body, i.e. offset from A_i by
arm_side*arm along the axle n = (-sin b, cos b), and its ground contact B_i is directly below.
A positive spin (about +y) rolls the wheel along +u, the core's sign of ``wheel_speed``.

Contact model. Each wheel touches the floor through a sphere of the wheel's radius centred on
the wheel centre: its single contact point is exactly B_i (a cylinder lying on a plane gets two
or more contact points across its width, whose moments about A_i differ). The sphere is fixed to
the wheel body, which can only spin about its axle, so it rolls like a thin wheel and its lateral
force is pure friction (condim 3: no torsional/rolling friction, which would add a steering torque
that the thesis's model has no term for). A cylinder of the wheel's width is the wheel's shape
against obstacles and in pictures.

Collision filter (contype/conaffinity bits): floor 1; obstacles 2. Tyre spheres collide with the
floor only; chassis, handle pole and wheel cylinders with obstacles only; robot parts never with
each other. Geom groups: 0 obstacles (what the laser sees), 1 robot, 2 floor, 3 tyre spheres.

Masses (see :class:`SimParams`): chassis + payload 30.5 kg, each steering body 0.5 kg (on its
axis), each wheel with its hub motor 1.5 kg -> total 38.5 kg. The split is chosen so that the
thesis's C_acc is what this model produces: when the platform accelerates at a, the ground pushes
each wheel forward by m_total*a/4, of which m_wheel*a accelerates the offset wheel itself; the
rest passes through the steering axis with the arm arm_side*L_arm, so the steering torque is
arm_side * L_arm * R * (m_total/4 - m_wheel) * phi_ddot, i.e.
C_acc = 0.0903 * 0.08 * (38.5/4 - 1.5) = 5.87e-2 kg m^2 (table 4.2), and a test measures it.
The thesis's 34 kg is AZIMUT-3's payload capacity; the 30.5 kg "chassis + payload" here is the
sprung mass the DEAs carry, the 1.47 m/s its top speed (the drive's set-point limit).

Actuators. Each steering hinge has a DEA: a position servo with stiffness K and damping D (from
the config's [dea]) about a set point that moves along a trapezoidal profile, so that the hinge
obeys the admittance X/F = 1/(Ds + K) of eq. 4.1 and the torque it applies is the torque
sensor's reading. Each spin hinge has a backdrivable velocity servo kv (w_ref - w), torque-
limited. The integrator is MuJoCo's "discrete" one, which treats both servos implicitly *and*
solves the contacts in the same metric (see SimParams.integrator for what goes wrong otherwise).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Iterable, Sequence
from xml.sax.saxutils import quoteattr

__all__ = [
    "BoxObstacle",
    "CylinderObstacle",
    "LaserParams",
    "SimParams",
    "PlatformSpec",
    "platform_spec",
    "build_mjcf",
    "build_model",
    "expected_c_acc",
    "corridor_walls",
    "obstacle_names",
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


# --------------------------------------------------------------------------------------------
# MJCF generation.


def _f(x: float) -> str:
    return repr(float(x))


def _v(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def _yaw_quat(yaw: float) -> str:
    return _v(math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0))


def _obstacle_xml(k: int, ob: Obstacle) -> str:
    common = (f'contype="{_BIT_OBSTACLE}" conaffinity="0" group="{GROUP_OBSTACLE}" '
              f'rgba="0.8 0.25 0.2 1"')
    if isinstance(ob, BoxObstacle):
        name = ob.name or f"obstacle{k}"
        lx, ly, lz = ob.size
        if min(lx, ly, lz) <= 0:
            raise ValueError(f"obstacle {name}: size must be positive, got {ob.size}")
        return (f'    <geom name={quoteattr(name)} type="box" pos="{_v(ob.center[0], ob.center[1], lz / 2)}" '
                f'quat="{_yaw_quat(ob.yaw)}" size="{_v(lx / 2, ly / 2, lz / 2)}" {common}/>')
    if isinstance(ob, CylinderObstacle):
        name = ob.name or f"obstacle{k}"
        if ob.radius <= 0 or ob.height <= 0:
            raise ValueError(f"obstacle {name}: radius and height must be positive")
        return (f'    <geom name={quoteattr(name)} type="cylinder" '
                f'pos="{_v(ob.center[0], ob.center[1], ob.height / 2)}" '
                f'size="{_v(ob.radius, ob.height / 2)}" {common}/>')
    raise TypeError(f"unknown obstacle type {type(ob).__name__}")


def build_mjcf(config: Any = None, sim: SimParams | None = None,
               obstacles: Iterable[Obstacle] = (), *, spec: PlatformSpec | None = None) -> str:
    """The MJCF text of the platform (at the world origin, facing +x) and the obstacles."""
    spec = spec or platform_spec(config, sim)
    s = spec.sim
    r = spec.wheel_radius
    k, d = spec.dea_k, spec.dea_d
    # Chassis inertia: a uniform box of the chassis's extents about its CoM.
    lx, ly, lz = 2 * s.chassis_half_x, 2 * s.chassis_half_y, s.chassis_top - s.chassis_bottom
    m = s.chassis_mass
    ixx, iyy, izz = m * (ly**2 + lz**2) / 12, m * (lx**2 + lz**2) / 12, m * (lx**2 + ly**2) / 12
    z_box = (s.chassis_bottom + s.chassis_top) / 2 - r  # heights relative to P (axle height)
    laser = s.laser
    laser_x = laser.mount_x if laser.mount_x is not None else s.chassis_half_x + 0.02
    # Wheel: solid disc of the wheel's mass; axle along the body's y.
    mw, hw = s.wheel_mass, s.wheel_width
    i_axle = mw * r * r / 2
    i_diam = mw * (3 * r * r + hw * hw) / 12
    ms = s.steer_mass
    i_fork = ms * 0.03**2  # a small fork: radius of gyration 3 cm about every axis
    spin_limit = s.propulsion_speed_limit / r

    lines = [
        '<mujoco model="azimut3">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{_f(s.timestep)}" integrator="{s.integrator}" cone="{s.cone}" '
        f'impratio="{_f(s.impratio)}" gravity="0 0 -9.81"/>',
        '  <visual><global offwidth="1280" offheight="960"/></visual>',
        '  <asset>',
        '    <texture name="grid" type="2d" builtin="checker" rgb1=".85 .85 .85" rgb2=".75 .75 .75" '
        'width="300" height="300"/>',
        '    <material name="grid" texture="grid" texrepeat="2 2" texuniform="true"/>',
        '  </asset>',
        '  <worldbody>',
        '    <light pos="0 0 6" dir="0 0 -1" directional="true"/>',
        f'    <geom name="floor" type="plane" size="0 0 0.05" material="grid" '
        f'friction="{_v(s.floor_friction, 0.005, 0.0001)}" contype="{_BIT_FLOOR}" conaffinity="0" '
        f'group="{GROUP_FLOOR}"/>',
    ]
    lines += [_obstacle_xml(i, ob) for i, ob in enumerate(obstacles)]
    robot_collide = (f'contype="0" conaffinity="{_BIT_OBSTACLE}" group="{GROUP_ROBOT}" '
                     f'friction="{_v(s.obstacle_friction, 0.005, 0.0001)}"')
    lines += [
        f'    <body name="chassis" pos="0 0 {_f(r)}">',
        '      <freejoint name="root"/>',
        f'      <inertial pos="0 0 {_f(s.chassis_com_height - r)}" mass="{_f(m)}" '
        f'diaginertia="{_v(ixx, iyy, izz)}"/>',
        f'      <geom name="chassis" type="box" pos="0 0 {_f(z_box)}" '
        f'size="{_v(s.chassis_half_x, s.chassis_half_y, lz / 2)}" rgba="0.2 0.35 0.8 1" {robot_collide}/>',
        f'      <geom name="handle_pole" type="capsule" fromto="0 0 {_f(s.chassis_top - r)} 0 0 '
        f'{_f(s.handle_height - r)}" size="{_f(s.handle_radius)}" rgba="0.3 0.3 0.3 1" {robot_collide}/>',
        '      <site name="P" pos="0 0 0" size="0.01"/>',
        f'      <site name="handle" pos="0 0 {_f(s.handle_height - r)}" size="0.02" rgba="1 0.6 0 1"/>',
        f'      <site name="laser" pos="{_v(laser_x, 0.0, laser.mount_z - r)}" size="0.02" '
        f'rgba="0 0.8 0 1"/>',
    ]
    for i, w in enumerate(spec.wheels):
        lo, hi = w.steer_min, w.steer_max
        offset = w.arm_side * w.arm
        lines += [
            f'      <body name="steer{i}" pos="{_v(w.axis[0], w.axis[1], 0.0)}">',
            f'        <joint name="steer{i}" type="hinge" axis="0 0 1" range="{_v(lo, hi)}" '
            f'armature="{_f(s.steer_armature)}"/>',
            f'        <inertial pos="0 0 0" mass="{_f(ms)}" diaginertia="{_v(i_fork, i_fork, i_fork)}"/>',
            f'        <geom name="fork{i}" type="capsule" fromto="0 0 0 0 {_f(offset)} 0" size="0.012" '
            f'contype="0" conaffinity="0" group="{GROUP_ROBOT}" rgba="0.5 0.5 0.5 1"/>',
            f'        <body name="wheel{i}" pos="{_v(0.0, offset, 0.0)}">',
            f'          <joint name="spin{i}" type="hinge" axis="0 1 0" armature="{_f(s.spin_armature)}"/>',
            f'          <inertial pos="0 0 0" mass="{_f(mw)}" diaginertia="{_v(i_diam, i_axle, i_diam)}"/>',
            f'          <geom name="tyre{i}" type="sphere" size="{_f(r)}" contype="0" '
            f'conaffinity="{_BIT_FLOOR}" condim="3" friction="{_v(s.floor_friction, 0.005, 0.0001)}" '
            f'group="{GROUP_TYRE}" rgba="0 0 0 0"/>',
            f'          <geom name="wheel{i}" type="cylinder" zaxis="0 1 0" size="{_v(r, hw / 2)}" '
            f'rgba="0.1 0.1 0.1 1" {robot_collide}/>',
            f'          <site name="contact{i}" pos="0 0 {_f(-r)}" size="0.008"/>',
            '        </body>',
            '      </body>',
        ]
    lines += ['    </body>', '  </worldbody>', '  <actuator>']
    # DEA: force = K*(ctrl - q) - D*qdot (gainprm K, biasprm [0, -K, -D]); the platform feeds
    # ctrl = ref + (D/K)*ref_dot so that force = K (ref - q) + D (ref_dot - qdot): the admittance
    # 1/(Ds + K) about a moving set point.
    for i in range(4):
        lines.append(
            f'    <general name="dea{i}" joint="steer{i}" gaintype="fixed" biastype="affine" '
            f'gainprm="{_f(k)}" biasprm="{_v(0.0, -k, -d)}" forcerange="{_v(-s.dea_torque_limit, s.dea_torque_limit)}"/>')
    for i in range(4):
        lines.append(
            f'    <velocity name="drive{i}" joint="spin{i}" kv="{_f(s.propulsion_kv)}" '
            f'ctrlrange="{_v(-spin_limit, spin_limit)}" '
            f'forcerange="{_v(-s.propulsion_torque_limit, s.propulsion_torque_limit)}"/>')
    lines += ['  </actuator>', '</mujoco>']
    return "\n".join(lines) + "\n"


def build_model(config: Any = None, sim: SimParams | None = None,
                obstacles: Iterable[Obstacle] = (), *, spec: PlatformSpec | None = None):
    """Compile the MJCF into a ``mujoco.MjModel``; returns (model, spec)."""
    import mujoco

    spec = spec or platform_spec(config, sim)
    xml = build_mjcf(spec=spec, obstacles=list(obstacles))
    return mujoco.MjModel.from_xml_string(xml), spec


def corridor_walls(length: float, width: float, *, start_x: float = 0.0, thickness: float = 0.1,
                   height: float = 1.0, closed_start: bool = False) -> list[BoxObstacle]:
    """Two side walls of a corridor along +x from ``start_x`` (inner faces at y = +-width/2)."""
    cx = start_x + length / 2
    off = width / 2 + thickness / 2
    walls = [BoxObstacle((cx, off), (length, thickness, height), name="wall_left"),
             BoxObstacle((cx, -off), (length, thickness, height), name="wall_right")]
    if closed_start:
        walls.append(BoxObstacle((start_x - thickness / 2, 0.0), (thickness, width + 2 * thickness, height),
                                 name="wall_start"))
    return walls


def obstacle_names(obstacles: Sequence[Obstacle]) -> list[str]:
    """The geom names build_mjcf gives these obstacles."""
    return [ob.name or f"obstacle{k}" for k, ob in enumerate(obstacles)]
