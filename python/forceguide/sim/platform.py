"""The simulated AZIMUT-3: MuJoCo model + data, its sensors and actuators, and the person's push.

What the controller sees (:meth:`Platform.read_frame`), per wheel i, exactly as a ``Frame``:

- ``steer_torque``: the DEA's torque sensor = MuJoCo's ``actuator_force`` of the steering
  actuator (the torque it applies to the wheel assembly about +z), plus a per-wheel bias and
  white Gaussian noise drawn from the platform's seeded ``numpy.random.Generator``;
- ``steer_angle``: the steering hinge's position beta_i (no noise: a 0.2 deg encoder);
- ``wheel_speed``: the spin hinge's velocity phi_dot_i (positive rolls along u(beta_i)).

What the controller commands (:meth:`Platform.apply_command`), a ``WheelCommand``:

- each steering set point drives the DEA, a spring-damper about the set point: actuator torque
  K (ref - beta) + D (ref_dot - beta_dot), the admittance X/F = 1/(Ds + K) of eq. 4.1, with
  ref moving to the commanded angle at most ``steer_rate_limit`` fast;
- each wheel speed drives the propulsion velocity servo, kv (w_ref - w) limited in torque,
  w_ref = commanded speed (+ the steering-coupling term, see SimParams).

What a person does (:meth:`Platform.set_push`): a force (and optionally a couple) at a point of
the chassis, in robot or world coordinates, held until changed; applied through
``xfrc_applied`` (force and torque at the chassis's centre of mass, world frame), refreshed before
every physics step so a body-fixed push turns with the robot. :meth:`true_wrench` is the ground
truth of the thesis's six-axis sensor: the applied wrench reduced to P, in the robot frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from .model import (GROUP_ROBOT, Obstacle, PlatformSpec, SimParams, build_mjcf, obstacle_names,
                    platform_spec)

__all__ = ["Platform", "Push", "Contact"]

_NOISE_BLOCK = 4096  # torque-noise samples drawn per refill (x4 wheels): same sequence, fewer calls


@dataclass(frozen=True)
class Push:
    """A push on the chassis. ``force`` and ``torque`` (a pure couple, usually about z) are 2-
    or 3-vectors; ``point`` (2- or 3-vector, None = the handle pole's top near P).
    ``frame`` = "robot": force, torque and point are in the robot frame (they turn with it);
    "world": all three in the world frame."""

    force: Sequence[float] = (0.0, 0.0, 0.0)
    point: Sequence[float] | None = None
    torque: Sequence[float] = (0.0, 0.0, 0.0)
    frame: str = "robot"


@dataclass(frozen=True)
class Contact:
    """A contact between a robot geom and an obstacle geom."""

    robot_geom: str
    obstacle_geom: str
    distance: float            #: signed distance, negative = penetration [m]
    position: tuple[float, float, float]  #: world [m]


def _vec3(v: Sequence[float] | None, default: np.ndarray) -> np.ndarray:
    if v is None:
        return default.copy()
    a = np.asarray(v, dtype=float).ravel()
    if a.size == 2:
        a = np.array([a[0], a[1], 0.0])
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise ValueError(f"expected a finite 2- or 3-vector, got {v!r}")
    return a


class Platform:
    """AZIMUT-3 in MuJoCo, built from the controller's configuration.

    ``config``: a ``forceguide.Config``, a ``ControllerParams`` or None (defaults).
    ``sim``: :class:`SimParams`. ``obstacles``: boxes / cylinders placed at generation time.
    ``pose``: (x, y, yaw) of P in the world at reset. ``steer``: initial steering angles (default
    Mode 3's: tangent to the circle through the axes, where the Controller starts).
    ``seed``: seeds the torque noise (and nothing else: MuJoCo itself is deterministic).
    """

    def __init__(self, config: Any = None, sim: SimParams | None = None,
                 obstacles: Iterable[Obstacle] = (), *, pose: Sequence[float] = (0.0, 0.0, 0.0),
                 steer: Sequence[float] | None = None, seed: int = 0):
        import mujoco

        self._mj = mujoco
        self.spec: PlatformSpec = platform_spec(config, sim)
        self.sim: SimParams = self.spec.sim
        self.obstacles = list(obstacles)
        self.xml = build_mjcf(spec=self.spec, obstacles=self.obstacles)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.timestep = float(m.opt.timestep)
        self.chassis_id = m.body("chassis").id
        self._steer_q = np.array([m.joint(f"steer{i}").qposadr[0] for i in range(4)])
        self._steer_v = np.array([m.joint(f"steer{i}").dofadr[0] for i in range(4)])
        self._spin_v = np.array([m.joint(f"spin{i}").dofadr[0] for i in range(4)])
        self._dea = np.array([m.actuator(f"dea{i}").id for i in range(4)])
        self._drive = np.array([m.actuator(f"drive{i}").id for i in range(4)])
        assert list(self._dea) == [0, 1, 2, 3] and list(self._drive) == [4, 5, 6, 7]
        self.handle_site = m.site("handle").id
        self.laser_site = m.site("laser").id
        self.p_site = m.site("P").id
        # Wheel constants (the model's own numbers, from the same spec).
        self._arm_signed = np.array([w.arm_side * w.arm for w in self.spec.wheels])
        self._steer_lo = np.array([w.steer_min for w in self.spec.wheels])
        self._steer_hi = np.array([w.steer_max for w in self.spec.wheels])
        self._radius = self.spec.wheel_radius
        self._d_over_k = self.spec.dea_d / self.spec.dea_k
        # Geoms: robot colliders (obstacle contacts) and obstacles.
        self.robot_geoms = np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] != 0
                                     and m.geom_conaffinity[g] & 2])
        names = obstacle_names(self.obstacles)
        self.obstacle_geoms = np.array([m.geom(n).id for n in names], dtype=int)
        self._is_robot = np.zeros(m.ngeom, dtype=bool)
        self._is_robot[self.robot_geoms] = True
        self._is_obstacle = np.zeros(m.ngeom, dtype=bool)
        self._is_obstacle[self.obstacle_geoms] = True
        self._bias = np.asarray(self.sim.torque_bias, dtype=float)
        self._noise_std = float(self.sim.torque_noise_std)
        self._initial_pose = tuple(float(v) for v in pose)
        self._initial_steer = None if steer is None else np.asarray(steer, dtype=float)
        self.reset(seed=seed)

    # ---------------------------------------------------------------------------- state

    def reset(self, pose: Sequence[float] | None = None, steer: Sequence[float] | None = None,
              seed: int | None = None) -> None:
        """Back to rest at ``pose`` with the wheels at ``steer`` (defaults: the constructor's)."""
        mj = self._mj
        m, d = self.model, self.data
        mj.mj_resetData(m, d)
        x, y, yaw = pose if pose is not None else self._initial_pose
        d.qpos[0:3] = (x, y, self._radius)
        d.qpos[3:7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        if steer is None:
            steer = self._initial_steer if self._initial_steer is not None else self.mode3_steer()
        steer = np.clip(np.asarray(steer, dtype=float), self._steer_lo, self._steer_hi)
        d.qpos[self._steer_q] = steer
        self._steer_ref = steer.copy()
        self._steer_target = steer.copy()
        self._steer_ref_dot = np.zeros(4)
        self._wheel_speed_cmd = np.zeros(4)
        d.ctrl[:] = 0.0
        d.ctrl[0:4] = steer
        self._push: Push | None = None
        self._push_world = (np.zeros(3), np.zeros(3), np.zeros(3))  # F, T, point (world)
        if seed is not None:
            self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self._noise = np.empty((0, 4))
        self._noise_k = 0
        mj.mj_forward(m, d)

    def mode3_steer(self) -> np.ndarray:
        """The Controller's Mode 3 default angles (tangent to the circle through the axes)."""
        from forceguide import _core

        params = _core.ControllerParams()
        params.geometry = self._core_geometry()
        sup = _core.Supervisor(params.geometry, params.supervisor)
        return np.asarray(sup.default_steer(_core.Mode.ROTATION), dtype=float)

    def _core_geometry(self):
        from forceguide import _core

        g = _core.Geometry()
        wheels = []
        for w in self.spec.wheels:
            cw = _core.WheelGeometry()
            cw.axis_x, cw.axis_y = w.axis
            cw.arm, cw.arm_side, cw.steer_min, cw.steer_max = w.arm, w.arm_side, w.steer_min, w.steer_max
            wheels.append(cw)
        g.wheels = wheels
        g.wheel_radius = self.spec.wheel_radius
        return g

    @property
    def time(self) -> float:
        return float(self.data.time)

    # ---------------------------------------------------------------------------- actuation

    def apply_command(self, wheels: Any = None, *, steer_angle: Sequence[float] | None = None,
                      wheel_speed: Sequence[float] | None = None) -> None:
        """Set the steering and wheel-speed set points (a ``WheelCommand`` or arrays of four).
        They hold until the next call."""
        if wheels is not None:
            steer_angle, wheel_speed = wheels.steer_angle, wheels.wheel_speed
        if steer_angle is not None:
            self._steer_target = np.clip(np.asarray(steer_angle, dtype=float), self._steer_lo,
                                         self._steer_hi)
        if wheel_speed is not None:
            self._wheel_speed_cmd = np.asarray(wheel_speed, dtype=float).copy()

    def set_push(self, push: Push | None = None, **kw: Any) -> None:
        """Set the person's push (see :class:`Push`; keyword arguments build one); None: no push."""
        if push is None and kw:
            push = Push(**kw)
        if push is not None and push.frame not in ("robot", "world"):
            raise ValueError(f"Push.frame must be 'robot' or 'world', got {push.frame!r}")
        self._push = push
        if push is not None:
            f = _vec3(push.force, np.zeros(3))
            t = _vec3(push.torque, np.zeros(3))
            p = _vec3(push.point, self._handle_local()) if push.frame == "robot" else \
                _vec3(push.point, self.data.site_xpos[self.handle_site].copy())
            self._push_local = (f, t, p)

    def _handle_local(self) -> np.ndarray:
        return self.model.site_pos[self.handle_site].copy()

    def _update_controls(self) -> None:
        """Per physics step: DEA set points (rate-limited), drive set points, the push."""
        d = self.data
        h = self.timestep
        # DEA reference: move toward the target at most steer_rate_limit.
        step = np.clip(self._steer_target - self._steer_ref, -self.sim.steer_rate_limit * h,
                       self.sim.steer_rate_limit * h)
        self._steer_ref = self._steer_ref + step
        self._steer_ref_dot = step / h
        d.ctrl[0:4] = self._steer_ref + self._d_over_k * self._steer_ref_dot
        w = self._wheel_speed_cmd
        if self.sim.steer_coupling_compensation:
            w = w - self._arm_signed * d.qvel[self._steer_v] / self._radius
        d.ctrl[4:8] = w
        # Push: to world, then to the centre of mass for xfrc_applied.
        xf = d.xfrc_applied[self.chassis_id]
        if self._push is None:
            xf[:] = 0.0
            self._push_world = (np.zeros(3), np.zeros(3), np.zeros(3))
            return
        f, t, p = self._push_local
        if self._push.frame == "robot":
            rot = d.xmat[self.chassis_id].reshape(3, 3)
            f, t = rot @ f, rot @ t
            p = d.xpos[self.chassis_id] + rot @ p
        com = d.xipos[self.chassis_id]
        xf[0:3] = f
        xf[3:6] = t + np.cross(p - com, f)
        self._push_world = (f, t, p)

    def step(self, n: int = 1) -> None:
        """Advance n physics steps (each refreshes the DEA references and the push)."""
        mj, m, d = self._mj, self.model, self.data
        for _ in range(n):
            self._update_controls()
            mj.mj_step(m, d)

    # ---------------------------------------------------------------------------- sensing

    def _next_noise(self) -> np.ndarray:
        if self._noise_k >= len(self._noise):
            self._noise = self.rng.normal(0.0, 1.0, size=(_NOISE_BLOCK, 4))
            self._noise_k = 0
        row = self._noise[self._noise_k]
        self._noise_k += 1
        return row

    def steer_actuator_torque(self) -> np.ndarray:
        """Exact torque of each DEA on its wheel about +z [N m] (no sensor bias or noise)."""
        return self.data.actuator_force[0:4].copy()

    def read_frame(self, frame: Any = None):
        """The wheel states as a ``forceguide.Frame`` (filled in place when given)."""
        from forceguide import _core

        d = self.data
        torque = d.actuator_force[0:4] + self._bias
        if self._noise_std > 0.0:
            torque = torque + self._noise_std * self._next_noise()
        if frame is None:
            return _core.Frame(torque, d.qpos[self._steer_q], d.qvel[self._spin_v])
        frame.steer_torque = torque
        frame.steer_angle = d.qpos[self._steer_q]
        frame.wheel_speed = d.qvel[self._spin_v]
        return frame

    def read_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(steer_torque, steer_angle, wheel_speed) as arrays, with the same noise as read_frame."""
        d = self.data
        torque = d.actuator_force[0:4] + self._bias
        if self._noise_std > 0.0:
            torque = torque + self._noise_std * self._next_noise()
        return torque, d.qpos[self._steer_q].copy(), d.qvel[self._spin_v].copy()

    def steer_angles(self) -> np.ndarray:
        return self.data.qpos[self._steer_q].copy()

    def steer_reference(self) -> np.ndarray:
        """The DEAs' current (rate-limited) set points [rad]."""
        return self._steer_ref.copy()

    def wheel_speeds(self) -> np.ndarray:
        return self.data.qvel[self._spin_v].copy()

    def true_wrench(self) -> np.ndarray:
        """The applied wrench reduced to P, in the robot frame: (fx, fy, tz) [N, N, N m].

        Exact: from the force, couple and point being applied (as of the last physics step),
        with the chassis's orientation of that step -- the ground truth of the thesis's 6-DOF
        sensor on the handle pole."""
        if self._push is None:
            return np.zeros(3)
        d = self.data
        f, t, p = self._push_world
        rot = d.xmat[self.chassis_id].reshape(3, 3)
        r = rot.T @ (p - d.xpos[self.chassis_id])
        fb, tb = rot.T @ f, rot.T @ t
        return np.array([fb[0], fb[1], tb[2] + r[0] * fb[1] - r[1] * fb[0]])

    def pose(self) -> np.ndarray:
        """(x, y, yaw) of P in the world [m, m, rad]."""
        q = self.data.qpos
        w, x, y, z = q[3:7]
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return np.array([q[0], q[1], yaw])

    def twist(self) -> np.ndarray:
        """Measured (true) twist of P in the robot frame: (vx, vy, wz) [m/s, m/s, rad/s]."""
        d = self.data
        # Free joint: qvel[0:3] linear velocity of the body origin (P) in the world, qvel[3:6]
        # angular velocity in the body frame.
        rot = d.xmat[self.chassis_id].reshape(3, 3)
        v = rot.T @ d.qvel[0:3]
        return np.array([v[0], v[1], d.qvel[5]])

    def world_velocity(self) -> np.ndarray:
        """(vx, vy) of P in the world and the yaw rate."""
        d = self.data
        rot = d.xmat[self.chassis_id].reshape(3, 3)
        w = rot @ d.qvel[3:6]
        return np.array([d.qvel[0], d.qvel[1], w[2]])

    def contact_points(self) -> np.ndarray:
        """Ground contact B_i of each wheel in the robot frame (x, y) [m]: the contact sites."""
        d = self.data
        rot = d.xmat[self.chassis_id].reshape(3, 3)
        out = np.empty((4, 2))
        for i in range(4):
            site = self.model.site(f"contact{i}").id
            out[i] = (rot.T @ (d.site_xpos[site] - d.xpos[self.chassis_id]))[0:2]
        return out

    # ---------------------------------------------------------------------------- collisions

    def in_collision(self) -> bool:
        """True if any robot geom touches any obstacle geom (MuJoCo contacts, never a map)."""
        d = self.data
        if d.ncon == 0 or self.obstacle_geoms.size == 0:
            return False
        g = d.contact.geom[: d.ncon]
        return bool(np.any(self._is_robot[g[:, 0]] & self._is_obstacle[g[:, 1]]) or
                    np.any(self._is_robot[g[:, 1]] & self._is_obstacle[g[:, 0]]))

    def obstacle_contacts(self) -> list[Contact]:
        """Every current contact between a robot geom and an obstacle."""
        d, m = self.data, self.model
        out = []
        for k in range(d.ncon):
            c = d.contact[k]
            a, b = int(c.geom1), int(c.geom2)
            if self._is_obstacle[a] and self._is_robot[b]:
                a, b = b, a
            if self._is_robot[a] and self._is_obstacle[b]:
                out.append(Contact(m.geom(a).name, m.geom(b).name, float(c.dist),
                                   tuple(float(v) for v in c.pos)))
        return out

    def clearance(self, distmax: float = 10.0) -> float:
        """Smallest signed distance between any robot geom and any obstacle [m] (mj_geomDistance;
        negative = penetration; ``distmax`` if nothing is nearer)."""
        mj, m, d = self._mj, self.model, self.data
        best = float(distmax)
        for a in self.robot_geoms:
            for b in self.obstacle_geoms:
                best = min(best, mj.mj_geomDistance(m, d, int(a), int(b), best, None))
        return best

    # ---------------------------------------------------------------------------- helpers

    def robot_geom_group(self) -> int:
        return GROUP_ROBOT

    def settle(self, seconds: float = 0.2) -> None:
        """Let the platform come to rest on its wheels (no push, zero wheel speed)."""
        push = self._push
        self._push = None
        self.step(max(1, int(round(seconds / self.timestep))))
        self.set_push(push)
