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
from typing import Any, Iterable, Sequence
from xml.sax.saxutils import quoteattr

from .model import (_BIT_FLOOR, _BIT_OBSTACLE, GROUP_FLOOR, GROUP_OBSTACLE, GROUP_ROBOT, GROUP_TYRE,
                    BoxObstacle, CylinderObstacle, Obstacle, PlatformSpec, SimParams, platform_spec)

__all__ = ["build_mjcf", "build_model", "corridor_walls", "obstacle_names"]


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
