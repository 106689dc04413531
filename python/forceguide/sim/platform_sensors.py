"""The simulated AZIMUT-3's sensors: what the controller sees, per wheel i, as a ``Frame``.

- ``steer_torque``: the DEA's torque sensor = the torque the steering actuator applied to the
  wheel assembly about +z over the last physics step (:meth:`PlatformSensors.steer_actuator_torque`),
  plus a per-wheel bias and white Gaussian noise from the platform's seeded generator;
- ``steer_angle``: the steering hinge's position beta_i (SimParams' encoder noise, if any);
- ``wheel_speed``: the spin hinge's velocity phi_dot_i (positive rolls along u(beta_i)).

The torque sample is the force over the step that just ended: a 1-step (1 ms) sensor latency.
A part of :class:`forceguide.sim.platform.Platform` (a mixin on its state).
"""
from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["PlatformSensors"]

_NOISE_BLOCK = 4096  # noise rows drawn per refill: the same sequence, fewer calls


class PlatformSensors:
    """The torque, angle and speed samples of the four wheels."""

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
