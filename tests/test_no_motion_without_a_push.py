"""Nobody pushes: the simulated platform must not move by itself (issue 11), whatever its
sensors do -- encoder noise, or one implausible sample of one sensor. The motion is the
simulator's ground truth (the chassis's twist), not the controller's opinion of it."""
from __future__ import annotations

import math

import numpy as np
import pytest

import forceguide as fg
from forceguide.sim import SimLoop, SimParams

SPEED_LIMIT = 0.02   #: [m/s] the issue's bound
YAW_LIMIT = 0.02     #: [rad/s]


class Glitch:
    """A Controller whose input frame at tick `at` has one sensor's reading replaced."""

    def __init__(self, config, signal: str, wheel: int, value, at: int):
        self.controller = fg.Controller(config)
        self.params = self.controller.params
        self.signal, self.wheel, self.value, self.at = signal, wheel, value, at
        self.tick = 0
        self.faults_at_glitch = None

    def step(self, frame, dt):
        glitch = self.tick == self.at
        if glitch:
            values = np.array(getattr(frame, self.signal))
            original = values.copy()
            values[self.wheel] = self.value(values[self.wheel])
            setattr(frame, self.signal, values)
        cmd = self.controller.step(frame, dt)
        if glitch:
            setattr(frame, self.signal, original)
            self.faults_at_glitch = cmd.faults
        self.tick += 1
        return cmd

    def reset(self):
        self.controller.reset()
        self.tick = 0


def _still(log, after: float = 0.0) -> tuple[float, float]:
    keep = log.t >= after
    return (float(np.max(np.hypot(log.twist[keep, 0], log.twist[keep, 1]))),
            float(np.max(np.abs(log.twist[keep, 2]))))


def test_encoder_noise_moves_nothing():
    """Angle noise of 1 mrad and speed noise of 0.05 rad/s on every wheel, for 6 s."""
    sim = SimParams(angle_noise_std=1e-3, speed_noise_std=0.05)
    log = SimLoop(sim=sim, seed=3, laser=False).run(6.0)
    speed, yaw = _still(log)
    assert speed <= SPEED_LIMIT and yaw <= YAW_LIMIT, (speed, yaw)
    assert np.all(np.isfinite(log.cmd_twist))


@pytest.mark.parametrize("signal, wheel, value, implausible", [
    ("steer_angle", 0, lambda v: v + 0.3, True),
    ("steer_angle", 2, lambda v: v + 0.05, True),
    ("wheel_speed", 1, lambda v: v + 100.0, True),
    ("wheel_speed", 3, lambda v: 1.7e308, True),
    ("steer_torque", 0, lambda v: v + 5.0, True),
    ("steer_torque", 3, lambda v: v + 50.0, True),
    ("steer_torque", 1, lambda v: -1e308, True),
    ("steer_angle", 1, lambda v: math.nan, True),
])
def test_one_bad_sample_moves_nothing(signal, wheel, value, implausible):
    """One sample of one sensor, 1 s into a run at rest: flagged, and no motion for 3 s."""
    config = fg.load_config()
    controller = Glitch(config, signal, wheel, value, at=1000)
    log = SimLoop(config, controller=controller, seed=0, laser=False).run(4.0)
    speed, yaw = _still(log)
    assert speed <= SPEED_LIMIT and yaw <= YAW_LIMIT, (speed, yaw)
    if implausible:
        assert controller.faults_at_glitch, "the implausible sample must raise a fault flag"
    assert np.all(np.isfinite(log.wrench_est)) and np.all(np.isfinite(log.cmd_twist))
    # and the estimator is not deaf afterwards: the last ticks see no push, and no fault
    assert log.faults[-1] == 0
