"""The simulated AZIMUT-3: MuJoCo model + data, built from the controller's configuration, and
the person's push.

The platform is one object in four modules, one per concept: what the controller sees
(:mod:`.platform_sensors`, read as a ``Frame``), what it commands (:mod:`.platform_actuators`,
a ``WheelCommand`` through the DEAs and the drives), where the platform is and what it touches
(:mod:`.platform_world`), and here the model, its state and the push.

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
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from .mjcf import build_mjcf, obstacle_names
from .model import Obstacle, PlatformSpec, SimParams, platform_spec
from .platform_actuators import PlatformActuators
from .platform_sensors import PlatformSensors
from .platform_world import Contact, PlatformInWorld

__all__ = ["Platform", "Push", "Contact"]

_isfinite = math.isfinite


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


class Platform(PlatformActuators, PlatformSensors, PlatformInWorld):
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

    # ---------------------------------------------------------------------------- the push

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

    # ---------------------------------------------------------------------------- helpers

    def settle(self, seconds: float = 0.3) -> None:
        """Let the platform come to rest on its wheels: steps with no push (the push is
        restored afterwards) and the current set points."""
        push = self._push
        self.set_push(None)
        self.step(max(1, int(round(seconds / self.timestep))))
        self.set_push(push)
