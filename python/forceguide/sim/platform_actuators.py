"""The simulated AZIMUT-3's actuators: what the controller commands reaches the wheels.

Each steering set point drives the DEA, a spring-damper about its set point: torque
K (ref - beta) + D (ref_dot - beta_dot), the admittance X/F = 1/(Ds + K) of eq. 4.1; ref moves to
the commanded angle along a trapezoidal profile (SimParams.steer_rate_limit/accel_limit). Each
wheel speed drives the propulsion velocity servo kv (w_ref - w), limited in torque; w_ref = the
commanded speed through the set points' first-order lag (SimParams.setpoint_time_constant,
applied equally to the steering targets) plus the rolling that the steering motion itself needs
(SimParams.steer_coupling_compensation). Before every physics step the push is written too.

A part of :class:`forceguide.sim.platform.Platform` (a mixin on its state, set up by its
constructor); the per-step code works on Python floats, as the platform's module says why.
"""
from __future__ import annotations

import math
import struct
from typing import Any, Sequence

__all__ = ["PlatformActuators"]

_sqrt = math.sqrt
_pack4 = struct.Struct("4d").pack_into
_pack6 = struct.Struct("6d").pack_into
_pack8 = struct.Struct("8d").pack_into


def _four(v: Any, name: str) -> list:
    """Four per-wheel values as a list (numpy arrays through tolist)."""
    out = v.tolist() if hasattr(v, "tolist") else list(v)
    if len(out) != 4:
        raise ValueError(f"{name}: expected 4 values (one per wheel), got {len(out)}")
    return out


class PlatformActuators:
    """The set points of the DEAs and the drives, and the physics step that applies them."""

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
