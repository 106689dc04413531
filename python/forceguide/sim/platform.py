"""The simulated AZIMUT-3: MuJoCo model + data, its sensors and actuators, and the person's push.

What the controller sees (:meth:`Platform.read_frame`), per wheel i, exactly as a ``Frame``:

- ``steer_torque``: the DEA's torque sensor = the torque the steering actuator applied to the
  wheel assembly about +z over the last physics step (:meth:`Platform.steer_actuator_torque`),
  plus a per-wheel bias and white Gaussian noise from the platform's seeded generator;
- ``steer_angle``: the steering hinge's position beta_i (no noise: a 0.2 deg encoder);
- ``wheel_speed``: the spin hinge's velocity phi_dot_i (positive rolls along u(beta_i)).

The torque sample is the force over the step that just ended: a 1-step (1 ms) sensor latency.

What the controller commands (:meth:`Platform.apply_command`), a ``WheelCommand``:

- each steering set point drives the DEA, a spring-damper about its set point: torque
  K (ref - beta) + D (ref_dot - beta_dot), the admittance X/F = 1/(Ds + K) of eq. 4.1; ref moves
  to the commanded angle along a trapezoidal profile (SimParams.steer_rate_limit/accel_limit);
- each wheel speed drives the propulsion velocity servo kv (w_ref - w), limited in torque;
  w_ref = the commanded speed through the set points' first-order lag
  (SimParams.setpoint_time_constant, applied equally to the steering targets) plus the rolling that the steering motion itself needs
  (SimParams.steer_coupling_compensation).

What a person does (:meth:`Platform.set_push`): a force (and optionally a couple) at a point of
the chassis, held until changed; applied through ``xfrc_applied`` (force and torque at the
chassis's centre of mass, world frame), refreshed before every physics step so that a push in
the robot frame turns with the robot. :meth:`Platform.true_wrench` is the ground truth of the
thesis's six-axis sensor: the applied wrench reduced to P, in the robot frame.

The per-step code works on Python floats (lists of four): at 4 elements that is several times
faster than numpy, and the whole closed loop must run at >= 20x real time.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from .mjcf import build_mjcf, obstacle_names
from .model import Obstacle, PlatformSpec, SimParams, platform_spec

__all__ = ["Platform", "Push", "Contact"]

_NOISE_BLOCK = 4096  # torque-noise rows drawn per refill: the same sequence, fewer calls
_isfinite = math.isfinite
_sqrt = math.sqrt
_pack4 = struct.Struct("4d").pack_into
_pack6 = struct.Struct("6d").pack_into
_pack8 = struct.Struct("8d").pack_into


@dataclass(frozen=True)
class Push:
    """A person's push on the chassis, held until changed.

    ``force`` [N] and ``torque`` [N m] (a pure couple, usually about z) are 2- or 3-vectors in
    ``frame``: "robot" (they turn with the platform: a hand on the handle) or "world" (a fixed
    direction: a rope). ``point`` is where the hand is, always a point of the chassis in robot
    coordinates [m] (2- or 3-vector, z from P which is at axle height; None = the top of the
    handle pole above P). :meth:`Platform.body_point` turns a world point into one."""

    force: Sequence[float] = (0.0, 0.0, 0.0)
    point: Sequence[float] | None = None
    torque: Sequence[float] = (0.0, 0.0, 0.0)
    frame: str = "robot"


@dataclass(frozen=True)
class Contact:
    """A contact between a robot geom and an obstacle geom."""

    robot_geom: str
    obstacle_geom: str
    distance: float                       #: signed distance, negative = penetration [m]
    position: tuple[float, float, float]  #: world [m]


def _vec3(v: Sequence[float] | None, default: Sequence[float]) -> list[float]:
    if v is None:
        return [float(x) for x in default]
    if type(v) is tuple or type(v) is list:  # the per-tick path: no numpy
        n = len(v)
        if n == 3:
            out = [float(v[0]), float(v[1]), float(v[2])]
        elif n == 2:
            out = [float(v[0]), float(v[1]), 0.0]
        else:
            out = None
        if out is not None and _isfinite(out[0]) and _isfinite(out[1]) and _isfinite(out[2]):
            return out
    a = np.asarray(v, dtype=float).ravel()
    if a.size == 2:
        a = np.array([a[0], a[1], 0.0])
    if a.size != 3 or not np.all(np.isfinite(a)):
        raise ValueError(f"expected a finite 2- or 3-vector, got {v!r}")
    return a.tolist()


def _four(v: Any, name: str) -> list:
    """Four per-wheel values as a list (numpy arrays through tolist)."""
    out = v.tolist() if hasattr(v, "tolist") else list(v)
    if len(out) != 4:
        raise ValueError(f"{name}: expected 4 values (one per wheel), got {len(out)}")
    return out


class _Gather:
    """Stands in for a view when the indices are irregular: ``tolist()`` and ``np.asarray``."""

    def __init__(self, array: np.ndarray, index: np.ndarray):
        self.array, self.index = array, index

    def tolist(self) -> list[float]:
        return self.array[self.index].tolist()

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self.array[self.index], dtype=dtype)


def _mat_t_vec(r: Sequence[float], v: Sequence[float]) -> list[float]:
    """R^T v."""
    return [r[0] * v[0] + r[3] * v[1] + r[6] * v[2],
            r[1] * v[0] + r[4] * v[1] + r[7] * v[2],
            r[2] * v[0] + r[5] * v[1] + r[8] * v[2]]


class Platform:
    """AZIMUT-3 in MuJoCo, built from the controller's configuration.

    ``config``: a ``forceguide.Config``, a ``ControllerParams`` or None (defaults).
    ``sim``: :class:`SimParams`. ``obstacles``: boxes / cylinders placed at generation time.
    ``pose``: (x, y, yaw) of P in the world at reset. ``steer``: initial steering angles (default:
    Mode 3's, tangent to the circle through the axes, where the Controller starts).
    ``seed``: seeds the torque noise (MuJoCo itself is deterministic).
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
        m, s = self.model, self.sim
        self.timestep = float(m.opt.timestep)
        self.chassis_id = m.body("chassis").id
        self._steer_q = np.array([m.joint(f"steer{i}").qposadr[0] for i in range(4)])
        self._steer_v = np.array([m.joint(f"steer{i}").dofadr[0] for i in range(4)])
        self._spin_v = np.array([m.joint(f"spin{i}").dofadr[0] for i in range(4)])
        if [m.actuator(f"dea{i}").id for i in range(4)] != [0, 1, 2, 3] or \
                [m.actuator(f"drive{i}").id for i in range(4)] != [4, 5, 6, 7]:
            raise RuntimeError("unexpected actuator order in the generated model")
        self.handle_site = m.site("handle").id
        self.laser_site = m.site("laser").id
        self.p_site = m.site("P").id
        self._com_local = m.body_ipos[self.chassis_id].tolist()  # chassis CoM, robot frame
        self._handle = m.site_pos[self.handle_site].tolist()     # default push point
        # the default push point's arm from the CoM, as set_push computes it for a given point
        self._handle_arm = [p - c for p, c in zip(self._handle, self._com_local)]
        self._contact_sites = [m.site(f"contact{i}").id for i in range(4)]
        self._wheel_bodies = np.array([m.body(f"wheel{i}").id for i in range(4)])
        # Per-wheel constants, from the same spec as the model.
        self._arm_signed = [w.arm_side * w.arm for w in self.spec.wheels]
        self._steer_lo = [w.steer_min for w in self.spec.wheels]
        self._steer_hi = [w.steer_max for w in self.spec.wheels]
        self._radius = self.spec.wheel_radius
        self._d_over_k = self.spec.dea_d / self.spec.dea_k
        self._implicit_spring = s.integrator == "discrete"
        self._dea_k = m.actuator_gainprm[0:4, 0].tolist()
        self._dea_b = m.actuator_biasprm[0:4, 0:3].tolist()
        self._dea_lim = m.actuator_forcerange[0:4].tolist()
        # the same numbers, column by column, for the per-step code
        self._dea_b0, self._dea_b1, self._dea_b2 = (list(col) for col in zip(*self._dea_b))
        self._dea_lo = [lim[0] for lim in self._dea_lim]
        self._dea_hi = [lim[1] for lim in self._dea_lim]
        h = self.timestep
        self._v_max, self._a_max = s.steer_rate_limit, s.steer_accel_limit
        # the profile's constants, as _steer_profile uses them: h, v_max, a h, -a h, 2 a, D/K
        ah = self._a_max * h
        self._profile_constants = (h, self._v_max, ah, -ah, 2.0 * self._a_max, self._d_over_k,
                                   self._implicit_spring)
        tau = s.setpoint_time_constant
        self._drive_alpha = 1.0 if tau <= 0.0 else 1.0 - math.exp(-h / tau)
        self._drive_filtered = self._drive_alpha < 1.0
        # Geoms: robot colliders (obstacle contacts) and obstacles.
        self.robot_geoms = np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] != 0
                                     and m.geom_conaffinity[g] & 2], dtype=int)
        self.obstacle_geoms = np.array([m.geom(n).id for n in obstacle_names(self.obstacles)],
                                       dtype=int)
        self._is_robot = np.zeros(m.ngeom, dtype=bool)
        self._is_robot[self.robot_geoms] = True
        self._is_obstacle = np.zeros(m.ngeom, dtype=bool)
        self._is_obstacle[self.obstacle_geoms] = True
        self._floor = m.geom("floor").id
        # Live views into MjData (valid for its lifetime; mj_resetData does not reallocate):
        # slices when the generated tree puts the joints at a regular stride, else index arrays.
        d = self.data
        self._q_steer = self._view(d.qpos, self._steer_q)
        self._v_steer = self._view(d.qvel, self._steer_v)
        self._v_spin = self._view(d.qvel, self._spin_v)
        self._z_wheel = self._view(d.xpos[:, 2], self._wheel_bodies)
        self._ctrl_dea = d.ctrl[0:4]
        # byte views for struct.pack_into, the cheapest per-step write of a few Python floats
        # (the same float64 values as a numpy assignment)
        self._ctrl_bytes = memoryview(d.ctrl[0:8]).cast("B")
        self._xfrc_bytes = memoryview(d.xfrc_applied[self.chassis_id]).cast("B")
        self._coupling = bool(s.steer_coupling_compensation)
        self._ctrl_drive = d.ctrl[4:8]
        self._xmat_chassis = d.xmat[self.chassis_id]
        self._xfrc_chassis = d.xfrc_applied[self.chassis_id]
        self._quat = d.qpos[3:7]
        self._qvel6 = d.qvel[0:6]
        self._act_force4 = d.actuator_force[0:4]
        self._bias = [float(b) for b in s.torque_bias]
        self._noise_std = float(s.torque_noise_std)
        self._angle_noise_std = float(s.angle_noise_std)
        self._speed_noise_std = float(s.speed_noise_std)
        self._encoder_noise = self._angle_noise_std > 0.0 or self._speed_noise_std > 0.0
        self._initial_pose = tuple(float(v) for v in pose)
        self._initial_steer = None if steer is None else [float(b) for b in steer]
        self.seed = int(seed)
        self.reset()

    @staticmethod
    def _view(array: np.ndarray, index: np.ndarray):
        """``array[index]`` as a live view when index is an arithmetic progression, else a
        callable-free fallback (a fancy-index is a copy: re-read it every time)."""
        steps = np.diff(index)
        if len(index) > 1 and np.all(steps == steps[0]) and steps[0] > 0:
            view = array[index[0]:index[-1] + 1:steps[0]]
            if np.shares_memory(view, array):
                return view
        return _Gather(array, index)

    # ---------------------------------------------------------------------------- state

    def reset(self, pose: Sequence[float] | None = None, steer: Sequence[float] | None = None,
              seed: int | None = None) -> None:
        """Back to rest at ``pose`` with the wheels at ``steer`` (defaults: the constructor's),
        no push, zero set points; ``seed`` restarts the torque noise (default: the same seed)."""
        mj, m, d = self._mj, self.model, self.data
        mj.mj_resetData(m, d)
        x, y, yaw = pose if pose is not None else self._initial_pose
        d.qpos[0:3] = (x, y, self._radius)
        d.qpos[3:7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        if steer is None:
            steer = self._initial_steer if self._initial_steer is not None else self.mode3_steer()
        steer = [min(max(float(b), lo), hi) for b, lo, hi in zip(steer, self._steer_lo, self._steer_hi)]
        d.qpos[self._steer_q] = steer
        self._ref = list(steer)        # DEA set points
        self._target_seen = list(steer)  # the target at the profile's last step
        self._target_cmd = list(steer)  # commanded steering angles
        self._target = list(steer)      # ... through the set-point lag (= _target_cmd without)
        self._ref_dot = [0.0] * 4
        self._steering = False
        self._drive_dirty = False
        self._w_cmd = [0.0] * 4        # drive set points after the drive's lag
        self._w_target = [0.0] * 4     # commanded wheel speeds
        d.ctrl[:] = 0.0
        d.ctrl[0:4] = steer
        self._push: Push | None = None
        d.xfrc_applied[:] = 0.0
        if seed is not None:
            self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self._noise: list[list[float]] = []
        self._noise_k = 0
        self._encoder_rng = np.random.default_rng([self.seed, 1])
        self._encoder: list[list[float]] = []
        self._encoder_k = 0
        mj.mj_forward(m, d)

    def core_geometry(self):
        """The platform's geometry as a ``forceguide.Geometry`` (what the estimator uses)."""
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

    def mode3_steer(self) -> np.ndarray:
        """The Controller's Mode 3 default angles (tangent to the circle through the axes)."""
        from forceguide import _core

        geometry = self.core_geometry()
        sup = _core.Supervisor(geometry, _core.SupervisorParams())
        return np.asarray(sup.default_steer(_core.Mode.ROTATION), dtype=float)

    @property
    def time(self) -> float:
        return float(self.data.time)

    # ---------------------------------------------------------------------------- actuation

    def apply_command(self, wheels: Any = None, *, steer_angle: Sequence[float] | None = None,
                      wheel_speed: Sequence[float] | None = None) -> None:
        """Set the steering and wheel-speed set points (a ``WheelCommand`` or arrays of four).
        They hold until the next call. Steering angles are clipped to the hinge's range."""
        if wheels is not None:
            steer_angle, wheel_speed = wheels.steer_angle, wheels.wheel_speed
        if steer_angle is not None:
            steer_angle = _four(steer_angle, "steer_angle")
        if wheel_speed is not None:
            wheel_speed = [float(w) for w in _four(wheel_speed, "wheel_speed")]
        self._command(steer_angle, wheel_speed)

    def _command(self, steer: list[float] | None, speed: list[float] | None) -> None:
        """apply_command's work, on lists of four floats (the loop's per-tick path)."""
        if steer is not None:
            # min(max(b, lo), hi), written out (the same result, NaN included)
            lo, hi = self._steer_lo, self._steer_hi
            b0, b1, b2, b3 = steer
            l0, l1, l2, l3 = lo
            h0, h1, h2, h3 = hi
            b0 = l0 if l0 > b0 else b0
            b1 = l1 if l1 > b1 else b1
            b2 = l2 if l2 > b2 else b2
            b3 = l3 if l3 > b3 else b3
            target = [h0 if h0 < b0 else b0, h1 if h1 < b1 else b1,
                      h2 if h2 < b2 else b2, h3 if h3 < b3 else b3]
            if target != self._target_cmd:
                self._target_cmd = target
                if not self._drive_filtered:
                    self._target = target
                self._steering = True
        if speed is not None:
            self._w_target = speed
            if not self._drive_filtered:
                self._w_cmd = speed
                if not self._steering:
                    self._ctrl_drive[:] = speed

    def body_point(self, world_point: Sequence[float]) -> np.ndarray:
        """A world point expressed in the robot frame (for :class:`Push`'s ``point``) [m]."""
        d = self.data
        rot = self._rotation()
        return rot.T @ (np.asarray(_vec3(world_point, (0, 0, 0))) - d.qpos[0:3])

    def set_push(self, push: Push | None = None, **kw: Any) -> None:
        """Set the person's push (a :class:`Push`, or its fields as keywords); None: no push.
        Takes effect from the next physics step."""
        if push is None and kw:
            push = Push(**kw)
        if push is not None:
            if push.frame not in ("robot", "world"):
                raise ValueError(f"Push.frame must be 'robot' or 'world', got {push.frame!r}")
            f = self._push_f = _vec3(push.force, (0, 0, 0))
            t = self._push_t = _vec3(push.torque, (0, 0, 0))
            if push.point is None:  # the handle: its arm is computed once
                p = self._push_p = self._handle
                self._push_arm = self._handle_arm
            else:
                p = self._push_p = _vec3(push.point, self._handle)
                self._push_arm = [p - c for p, c in zip(p, self._com_local)]
            self._push_in_robot = in_robot = push.frame == "robot"
            # a robot-frame push's wrench at P does not depend on the state: once per push
            self._push_wrench = (f[0], f[1], t[2] + p[0] * f[1] - p[1] * f[0]) if in_robot else None
            if not (f[0] or f[1] or f[2] or t[0] or t[1] or t[2]):
                push = None
        self._push = push
        if push is None:
            self.data.xfrc_applied[self.chassis_id] = 0.0

    @property
    def push(self) -> Push | None:
        return self._push

    def _steer_profile(self) -> list[float]:
        """Advances the DEA set points over the coming step (their speeds v over the step in
        ``_ref_dot``); returns the four DEA controls to write.

        A trapezoidal profile toward the target: speed <= steer_rate_limit, acceleration <=
        steer_accel_limit, landing on the target. The control is ctrl = ref + (D/K) v. The
        "discrete" integrator applies the servo's spring and damper at the *end* of the step
        (the h D + h^2 K of its metric), so there ref is the set point at t + h; with the other
        integrators the spring acts at the start and ref is the set point at t. Either way the
        force over the step is the admittance's K (ref - beta) + D (v - beta_dot) with both terms
        at one instant (a mismatch would add a spurious K v h: 1.6 N m at 2 rad/s)."""
        h, vmax, ah, nah, a2, dk, implicit = self._profile_constants
        ctrl = [0.0] * 4
        moving = False
        ref, ref_dot, target = self._ref, self._ref_dot, self._target
        previous = self._target_seen
        self._target_seen = list(target)
        # min(...) and max(...) below are written out as comparisons (the same results)
        for i in (0, 1, 2, 3):
            r = ref[i]
            tg = target[i]
            err = tg - r
            mag = abs(err)
            v_des = vmax
            x = _sqrt(a2 * mag)
            if x < v_des:
                v_des = x
            x = mag / h
            if x < v_des:
                v_des = x
            if err < 0.0:
                v_des = -v_des
            # the target's own rate as a feedforward: a set point that moves smoothly (the
            # core's coordinated steering) is tracked without lag, a jump is approached as before
            rate = (tg - previous[i]) / h
            v_des += vmax if rate > vmax else -vmax if rate < -vmax else rate
            v_des = vmax if v_des > vmax else -vmax if v_des < -vmax else v_des
            v0 = ref_dot[i]
            x = v_des - v0
            if nah > x:
                x = nah
            if ah < x:
                x = ah
            v = v0 + x
            if abs(v) * h > mag:  # would pass the target: land on it
                v = err / h
                nxt = tg
            else:
                nxt = r + v * h
            ctrl[i] = (nxt if implicit else r) + dk * v
            ref[i] = nxt
            ref_dot[i] = v
            if not moving and (v != 0.0 or err != 0.0):
                moving = True
        self._steering = moving
        if not moving:
            self._drive_dirty = True  # drop the steering-coupling term from the drive set point
        return ctrl

    def _update_controls(self) -> None:
        """Before each physics step: the drive's lag, the DEA set points, the push."""
        if self._drive_filtered:
            alpha = self._drive_alpha
            w0, w1, w2, w3 = self._w_cmd
            t0, t1, t2, t3 = self._w_target
            self._w_cmd = drive = [w0 + alpha * (t0 - w0), w1 + alpha * (t1 - w1),
                                   w2 + alpha * (t2 - w2), w3 + alpha * (t3 - w3)]
            if self._target != self._target_cmd:
                # the same lag on the steering targets keeps the set points consistent
                b0, b1, b2, b3 = self._target
                c0, c1, c2, c3 = self._target_cmd
                e0, e1, e2, e3 = c0 - b0, c1 - b1, c2 - b2, c3 - b3
                self._target = [b0 + alpha * e0 if abs(e0) > 1e-9 else c0,
                                b1 + alpha * e1 if abs(e1) > 1e-9 else c1,
                                b2 + alpha * e2 if abs(e2) > 1e-9 else c2,
                                b3 + alpha * e3 if abs(e3) > 1e-9 else c3]
                self._steering = True
        else:
            drive = None
        if self._steering:
            ctrl = self._steer_profile()
            v = self._ref_dot
            if self._coupling:
                # rolling radius: wheel centre to the middle of the tyre's soft penetration
                # (where MuJoCo measures slip); the floor is z = 0
                z0, z1, z2, z3 = self._z_wheel.tolist()
                r0 = self._radius
                w0, w1, w2, w3 = self._w_cmd
                s0, s1, s2, s3 = self._arm_signed
                drive = [w0 - s0 * v[0] / (0.5 * (z0 + r0)), w1 - s1 * v[1] / (0.5 * (z1 + r0)),
                         w2 - s2 * v[2] / (0.5 * (z2 + r0)), w3 - s3 * v[3] / (0.5 * (z3 + r0))]
            else:
                drive = self._w_cmd
            _pack8(self._ctrl_bytes, 0, *ctrl, *drive)  # ctrl[0:4] DEAs, ctrl[4:8] drives
        elif self._drive_dirty:
            _pack4(self._ctrl_bytes, 32, *self._w_cmd)
            self._drive_dirty = False
        elif drive is not None:
            _pack4(self._ctrl_bytes, 32, *drive)
        if self._push is not None:
            # xfrc_applied: force and torque at the chassis's centre of mass, world frame.
            r0, r1, r2, r3, r4, r5, r6, r7, r8 = self._xmat_chassis.tolist()
            fx, fy, fz = self._push_f
            tx, ty, tz = self._push_t
            if self._push_in_robot:  # R f, R t
                fx, fy, fz = (r0 * fx + r1 * fy + r2 * fz, r3 * fx + r4 * fy + r5 * fz,
                              r6 * fx + r7 * fy + r8 * fz)
                tx, ty, tz = (r0 * tx + r1 * ty + r2 * tz, r3 * tx + r4 * ty + r5 * tz,
                              r6 * tx + r7 * ty + r8 * tz)
            ax, ay, az = self._push_arm  # from the CoM to the hand, world: R arm
            ax, ay, az = (r0 * ax + r1 * ay + r2 * az, r3 * ax + r4 * ay + r5 * az,
                          r6 * ax + r7 * ay + r8 * az)
            _pack6(self._xfrc_bytes, 0,  # = self._xfrc_chassis[:]
                   fx, fy, fz,
                   tx + ay * fz - az * fy,
                   ty + az * fx - ax * fz,
                   tz + ax * fy - ay * fx)

    def step(self, n: int = 1) -> None:
        """Advance n physics steps (each refreshes the set points and the push)."""
        mj_step, m, d, update = self._mj.mj_step, self.model, self.data, self._update_controls
        for _ in range(n):
            update()
            mj_step(m, d)

    # ---------------------------------------------------------------------------- sensing

    def _torque_list(self) -> list[float]:
        if not self._implicit_spring:
            return self._act_force4.tolist()
        c0, c1, c2, c3 = self._ctrl_dea.tolist()
        q0, q1, q2, q3 = self._q_steer.tolist()
        v0, v1, v2, v3 = self._v_steer.tolist()
        k, b0, b1, b2 = self._dea_k, self._dea_b0, self._dea_b1, self._dea_b2
        out = [k[0] * c0 + b0[0] + b1[0] * q0 + b2[0] * v0,
               k[1] * c1 + b0[1] + b1[1] * q1 + b2[1] * v1,
               k[2] * c2 + b0[2] + b1[2] * q2 + b2[2] * v2,
               k[3] * c3 + b0[3] + b1[3] * q3 + b2[3] * v3]
        lo, hi = self._dea_lo, self._dea_hi
        for i in (0, 1, 2, 3):
            x = out[i]
            if not lo[i] <= x <= hi[i]:
                out[i] = min(max(x, lo[i]), hi[i])
        return out

    def steer_actuator_torque(self) -> np.ndarray:
        """Exact torque of each DEA on its wheel about +z over the last step [N m] (no bias or
        noise).

        With the "discrete" integrator that is the servo law at the post-step state,
        K (ctrl - beta) - D beta_dot with beta, beta_dot after the step: the integrator applies
        the spring and damper implicitly, and this is the torque that changed the wheel's
        momentum. (``actuator_force`` holds the law at the pre-step state; it differs by the
        step's K d(beta) + D d(beta_dot), e.g. 1.6 N m while steering at 2 rad/s.) With the other
        integrators: MuJoCo's ``actuator_force``."""
        return np.array(self._torque_list())

    def _sensed_torque(self) -> list[float]:
        t0, t1, t2, t3 = self._torque_list()
        b = self._bias
        if self._noise_std > 0.0:
            k = self._noise_k
            if k >= len(self._noise):
                self._noise = self.rng.normal(0.0, self._noise_std, size=(_NOISE_BLOCK, 4)).tolist()
                k = 0
            e = self._noise[k]
            self._noise_k = k + 1
            return [t0 + b[0] + e[0], t1 + b[1] + e[1], t2 + b[2] + e[2], t3 + b[3] + e[3]]
        return [t0 + b[0], t1 + b[1], t2 + b[2], t3 + b[3]]

    def sense(self) -> tuple[list[float], list[float], list[float]]:
        """(steer_torque, steer_angle, wheel_speed) as lists of four: one sensor sample (the
        torque with its bias and the next noise draw)."""
        angle = self._q_steer.tolist()
        if not self._implicit_spring:
            if self._encoder_noise:
                return self._sensed_torque(), *self._noisy_encoders(angle, self._v_spin.tolist())
            return self._sensed_torque(), angle, self._v_spin.tolist()
        # _sensed_torque and _torque_list inline (the per-tick path), the same arithmetic
        q0, q1, q2, q3 = angle
        c0, c1, c2, c3 = self._ctrl_dea.tolist()
        v0, v1, v2, v3 = self._v_steer.tolist()
        k, b0, b1, b2 = self._dea_k, self._dea_b0, self._dea_b1, self._dea_b2
        t0 = k[0] * c0 + b0[0] + b1[0] * q0 + b2[0] * v0
        t1 = k[1] * c1 + b0[1] + b1[1] * q1 + b2[1] * v1
        t2 = k[2] * c2 + b0[2] + b1[2] * q2 + b2[2] * v2
        t3 = k[3] * c3 + b0[3] + b1[3] * q3 + b2[3] * v3
        lo, hi = self._dea_lo, self._dea_hi
        if not (lo[0] <= t0 <= hi[0] and lo[1] <= t1 <= hi[1] and lo[2] <= t2 <= hi[2]
                and lo[3] <= t3 <= hi[3]):
            t0, t1, t2, t3 = (min(max(x, lo[i]), hi[i]) if not lo[i] <= x <= hi[i] else x
                              for i, x in enumerate((t0, t1, t2, t3)))
        b = self._bias
        if self._noise_std > 0.0:
            n = self._noise_k
            if n >= len(self._noise):
                self._noise = self.rng.normal(0.0, self._noise_std, size=(_NOISE_BLOCK, 4)).tolist()
                n = 0
            e = self._noise[n]
            self._noise_k = n + 1
            torque = [t0 + b[0] + e[0], t1 + b[1] + e[1], t2 + b[2] + e[2], t3 + b[3] + e[3]]
        else:
            torque = [t0 + b[0], t1 + b[1], t2 + b[2], t3 + b[3]]
        if self._encoder_noise:
            return torque, *self._noisy_encoders(angle, self._v_spin.tolist())
        return torque, angle, self._v_spin.tolist()

    def _noisy_encoders(self, angle: list[float], speed: list[float]) -> tuple[list[float], list[float]]:
        """The angles and speeds with their encoders' white noise, from a generator of their own
        (the torque noise's sequence is the same with or without it)."""
        n = self._encoder_k
        if n >= len(self._encoder):
            self._encoder = self._encoder_rng.normal(0.0, 1.0, size=(_NOISE_BLOCK, 8)).tolist()
            n = 0
        e = self._encoder[n]
        self._encoder_k = n + 1
        sa, ss = self._angle_noise_std, self._speed_noise_std
        return ([angle[i] + sa * e[i] for i in range(4)], [speed[i] + ss * e[4 + i] for i in range(4)])

    def read_frame(self, frame: Any = None):
        """The wheel states as a ``forceguide.Frame`` (filled in place when given)."""
        torque, angle, speed = self.sense()
        if frame is None:
            from forceguide import _core

            return _core.Frame(torque, angle, speed)
        frame.steer_torque = torque
        frame.steer_angle = angle
        frame.wheel_speed = speed
        return frame

    def read_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(steer_torque, steer_angle, wheel_speed) arrays, as read_frame (same noise stream)."""
        torque, angle, speed = self.sense()
        return np.array(torque), np.array(angle), np.array(speed)

    def steer_angles(self) -> np.ndarray:
        return np.array(self._q_steer.tolist())

    def steer_reference(self) -> np.ndarray:
        """The DEAs' current (profiled) set points [rad]."""
        return np.array(self._ref)

    def wheel_speeds(self) -> np.ndarray:
        return np.array(self._v_spin.tolist())

    def true_wrench(self) -> tuple[float, float, float]:
        """The applied wrench reduced to P, in the robot frame: (fx, fy, tz) [N, N, N m].

        Exact, from the push being applied (never from a sensor): the ground truth of the
        thesis's six-axis sensor on the handle pole. A world-frame push is rotated with the
        orientation the next physics step uses."""
        if self._push is None:
            return (0.0, 0.0, 0.0)
        if self._push_wrench is not None:  # a robot-frame push: computed by set_push
            return self._push_wrench
        f, t, p = self._push_f, self._push_t, self._push_p
        rot = self._xmat_chassis.tolist()
        f, t = _mat_t_vec(rot, f), _mat_t_vec(rot, t)
        return (f[0], f[1], t[2] + p[0] * f[1] - p[1] * f[0])

    def _rotation(self) -> np.ndarray:
        """Chassis orientation of the current state (from qpos; xmat is one step older)."""
        rot = np.empty(9)
        self._mj.mju_quat2Mat(rot, self.data.qpos[3:7])
        return rot.reshape(3, 3)

    @property
    def handle_point(self) -> tuple[float, float, float]:
        """The default push point, the top of the handle pole, in robot coordinates [m]."""
        return tuple(self._handle)

    def pose(self) -> np.ndarray:
        """(x, y, yaw) of P in the world [m, m, rad]."""
        q = self.data.qpos
        w, x, y, z = q[3:7]
        return np.array([q[0], q[1], math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))])

    def twist(self) -> np.ndarray:
        """True twist of P in the robot frame: (vx, vy, wz) [m/s, m/s, rad/s]."""
        # Free joint: qvel[0:3] is the linear velocity of the body origin (P) in the world,
        # qvel[3:6] the angular velocity in the body frame. R^T v with R from the quaternion.
        w, x, y, z = self._quat.tolist()
        vx, vy, vz, _, _, wz = self._qvel6.tolist()
        bx = (1 - 2 * (y * y + z * z)) * vx + 2 * (x * y + w * z) * vy + 2 * (x * z - w * y) * vz
        by = 2 * (x * y - w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z + w * x) * vz
        return np.array((bx, by, wz))

    def world_velocity(self) -> np.ndarray:
        """(vx, vy) of P in the world and the yaw rate [m/s, m/s, rad/s]."""
        d = self.data
        w = self._rotation() @ d.qvel[3:6]
        return np.array([d.qvel[0], d.qvel[1], w[2]])

    def contact_points(self) -> np.ndarray:
        """Ground contact B_i of each wheel in the robot frame (x, y) [m] (the contact sites,
        as of the last forward pass)."""
        d = self.data
        rot = d.xmat[self.chassis_id].reshape(3, 3)
        out = np.empty((4, 2))
        for i, site in enumerate(self._contact_sites):
            out[i] = (rot.T @ (d.site_xpos[site] - d.xpos[self.chassis_id]))[0:2]
        return out

    # ---------------------------------------------------------------------------- collisions

    def in_collision(self) -> bool:
        """True if any robot geom touches any obstacle geom (MuJoCo contacts, never a map)."""
        d = self.data
        n = d.ncon
        if n == 0 or self.obstacle_geoms.size == 0:
            return False
        contact = d.contact
        g1 = contact.geom1.tolist()
        floor = self._floor
        # By the collision filter every contact is tyre-floor or robot-obstacle: look closer
        # only at contacts that do not involve the floor (usually none: geom2 is not even read).
        if g1.count(floor) == n:
            return False
        g2 = contact.geom2.tolist()
        is_robot, is_obstacle = self._is_robot, self._is_obstacle
        for a, b in zip(g1, g2):
            if a != floor and b != floor and ((is_robot[a] and is_obstacle[b]) or
                                              (is_robot[b] and is_obstacle[a])):
                return True
        return False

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
        """Smallest signed distance between any robot geom and any obstacle [m]
        (``mj_geomDistance``; negative = penetration; ``distmax`` if nothing is nearer)."""
        mj, m, d = self._mj, self.model, self.data
        best = float(distmax)
        for a in self.robot_geoms:
            for b in self.obstacle_geoms:
                best = min(best, mj.mj_geomDistance(m, d, int(a), int(b), best, None))
        return best

    # ---------------------------------------------------------------------------- helpers

    def settle(self, seconds: float = 0.3) -> None:
        """Let the platform come to rest on its wheels: steps with no push (the push is
        restored afterwards) and the current set points."""
        push = self._push
        self.set_push(None)
        self.step(max(1, int(round(seconds / self.timestep))))
        self.set_push(push)
