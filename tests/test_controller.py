"""The Controller facade as a stream: a push moves the platform; bad frames stop it safely."""
from __future__ import annotations

import math

import numpy as np
import pytest

import forceguide as fg
from conftest import arm_signed, contact_points

DT = 1e-3


def push_torques(geometry, beta, fx, tz=0.0, rho=fg.WrenchEstimatorParams().rho):
    """Steering torques of a wrench at P on a platform whose contacts are springs, stiffness k
    along the rolling direction and rho k along the axle (docs/physics.md; rho = 0 is the
    thesis's rigid statics: the min-norm balance by rolling forces alone). Solved here from the
    definition: K d = w, f_i = -k u_i . (displacement of contact i)."""
    beta = np.asarray(beta, dtype=float)
    b = contact_points(geometry, beta)
    stiffness = np.zeros((3, 3))
    rows = []
    for i, x in enumerate(beta):
        j = np.array([[1.0, 0.0, -b[i, 1]], [0.0, 1.0, b[i, 0]]])  # contact displacement per d
        u, n = np.array([math.cos(x), math.sin(x)]), np.array([-math.sin(x), math.cos(x)])
        stiffness += j.T @ (np.outer(u, u) + rho * np.outer(n, n)) @ j
        rows.append(u @ j)
    w = np.array([fx, 0.0, tz])
    if rho == 0.0:  # parallel wheels leave K singular: the min-norm balance
        f, *_ = np.linalg.lstsq(np.array(rows).T, -w, rcond=None)
    else:
        f = -np.array(rows) @ np.linalg.solve(stiffness, w)
    return arm_signed(geometry) * f


def shrink_fx_parallel(params) -> float:
    """The Bayesian estimate's gain on fx with parallel wheels: fx puts -fx/4 on each wheel
    whatever rho (||G e_x||^2 = 1/4, orthogonal to the tz column), so the posterior mean is
    fx s2 / (s2 + sigma_f^2 / sigma_F^2) (docs/physics.md, 'Inverting G')."""
    s2 = 0.25
    return s2 / (s2 + (params.estimator.force_noise / params.estimator.prior_force) ** 2)


def ideal_params(params=None):
    """ControllerParams for ideal wheels (default ones unless given): they steer without inertia,
    their tyres never fight while the ICR moves nor their drives under a push's load, and their
    steering does not yield, so the estimator is told to remove none of it (estimator.
    steer_inertia, slew_mass, load_fight and creep_damping 0; docs/physics.md, "Applied wrench")."""
    params = fg.ControllerParams() if params is None else params
    estimator = params.estimator
    estimator.steer_inertia = 0.0
    estimator.slew_mass = 0.0
    estimator.load_fight = 0.0
    estimator.creep_damping = 0.0
    params.estimator = estimator
    return params


def ideal_wheels(geometry, command, previous_steer, dt):
    """What ideal wheels measure after a tick: the commanded angles, and the commanded rolling
    speed less the spin the steering itself causes (turning about A_i moves the offset contact
    by -arm_side*L_arm*beta_dot along u, which the drive adds, as the simulated platform's does).
    Returns (angles, measured wheel speeds, commanded rolling speeds)."""
    steer = np.asarray(command.wheels.steer_angle).copy()
    rolling = np.asarray(command.wheels.wheel_speed).copy()
    spin = arm_signed(geometry) * (steer - np.asarray(previous_steer)) / dt / geometry.wheel_radius
    return steer, rolling - spin, rolling


class IdealPlatform:
    """Ideal wheels (:func:`ideal_wheels`) under a constant push, on a platform with the mass
    C_acc was calibrated for: accelerating it, the ground pushes each wheel along its rolling
    direction, a torque arm_side * C_acc * the wheel's rolling acceleration (eq. 4.3)."""

    def __init__(self, controller, fx, tz=0.0):
        self.g = controller.params.geometry
        self.c_acc = controller.params.estimator.c_acc
        self.side = np.array([w.arm_side for w in self.g.wheels])
        self.fx, self.tz = fx, tz
        self.steer = np.asarray(controller.last.wheels.steer_angle).copy()
        self.speed = np.zeros(4)
        self.rolling = np.zeros(4)
        self.accel = np.zeros(4)

    def frame(self):
        torque = push_torques(self.g, self.steer, self.fx, self.tz) + self.side * self.c_acc * self.accel
        return fg.Frame(torque, self.steer, self.speed)

    def follow(self, command):
        previous = self.rolling
        self.steer, self.speed, self.rolling = ideal_wheels(self.g, command, self.steer, DT)
        self.accel = (self.rolling - previous) / DT


def drive(controller, fx, seconds, tz=0.0, external=None):
    """Closed loop on an :class:`IdealPlatform`. `external`: a Wrench that drives the ticks
    (step_with_wrench) instead of the estimate."""
    platform = IdealPlatform(controller, fx, tz)
    history = []
    for _ in range(round(seconds / DT)):
        frame = platform.frame()
        c = controller.step(frame, DT) if external is None else controller.step_with_wrench(frame, external, DT)
        history.append((int(c.mode), c.twist.vx, c.twist.vy, c.twist.wz, c.estimate.wrench.fx,
                        c.estimate.wrench.tz, c.faults, c.wrench.fx, c.user_twist.vx))
        platform.follow(c)
    return np.array(history)


def test_forward_push_from_rest_goes_to_mode_1_and_approaches_f_over_d():
    ctl = fg.Controller(ideal_params())
    h = drive(ctl, 3.0, 8.0)
    p = ctl.params.motion_assistance
    assert h[0, 0] == 3 and h[-1, 0] == 1
    # the force must stay above C_tf for c_dwell before Mode 1 is chosen (issue 11)
    assert np.argmax(h[:, 0] == 1) * DT >= ctl.params.mode_selector.c_dwell
    assert np.all(h[:, 6] == 0)  # ideal wheels are plausible: no frame rejected
    # estimate of the push on parallel wheels: no longer 3.0 exactly but the Bayesian posterior
    # mean, shrunk toward the prior (issue 11); 1e-4: the compensation of eq. 4.3 now comes from
    # the model of the commanded motion (5 ms drive lag), and the last of the acceleration leaves
    # a trace of it (2e-5 at 8 s, 1e-6 at 12 s)
    fx = 3.0 * shrink_fx_parallel(ctl.params)
    np.testing.assert_allclose(h[-1, 4], fx, rtol=1e-4)
    assert h[-1, 1] == pytest.approx(fx / p.d_ttf, rel=0.01)  # 8 s >> M/D = 1.1 s
    assert np.all(h[:, 2] == 0)


def test_hard_push_saturates_at_vymax_and_torque_turns_left():
    ctl = fg.Controller(ideal_params())
    h = drive(ctl, 30.0, 4.0, tz=3.0)
    assert h[-1, 1] == pytest.approx(ctl.params.motion_assistance.v_max)
    assert h[-1, 3] > 0


def test_bad_frame_stops_safely_and_does_not_poison_the_state():
    # Ideal wheels that follow the commands, and a platform moving when the bad frames come: a
    # platform whose wheels never follow their set points is now itself a (latched) fault, and
    # at rest a safe stop would show nothing (issue 11).
    reference, faulty = fg.Controller(ideal_params()), fg.Controller(ideal_params())
    platform = IdealPlatform(reference, 5.0)
    for _ in range(2000):  # the same frames for both, from the reference's closed loop
        frame = platform.frame()
        c_ref = reference.step(frame, DT)
        c = faulty.step(frame, DT)
        platform.follow(c_ref)
    assert c_ref.faults == 0 and c_ref.twist.vx > 0.1 and c.twist.vx == c_ref.twist.vx
    good = platform.frame()
    torque, beta, speed = good.steer_torque, good.steer_angle, good.wheel_speed
    for bad, flag in ((fg.Frame([math.nan, 0, 0, 0], beta, speed), fg.FAULT_STEER_TORQUE),
                      (fg.Frame(torque, [0, math.inf, 0, 0], speed), fg.FAULT_STEER_ANGLE),
                      (fg.Frame(torque, beta, [0, 0, -math.inf, 0]), fg.FAULT_WHEEL_SPEED)):
        c = faulty.step(bad, DT)
        assert c.faults & flag
        assert (c.twist.vx, c.twist.vy, c.twist.wz) == (0.0, 0.0, 0.0)
        assert np.all(np.asarray(c.wheels.wheel_speed) == 0.0)
    assert faulty.step(good, 0.0).faults & fg.FAULT_DT
    assert faulty.step(good, -1e-3).faults & fg.FAULT_DT
    assert faulty.step(good, math.nan).faults & fg.FAULT_DT
    c_ref = reference.step(good, DT)
    c = faulty.step(good, DT)
    assert c.faults == 0
    # the filters never saw the bad frames: bit for bit the reference's
    np.testing.assert_allclose(c.estimate.torque_filtered, c_ref.estimate.torque_filtered, rtol=0, atol=0)
    assert c.mode == c_ref.mode
    assert all(math.isfinite(v) for v in (c.twist.vx, c.twist.vy, c.twist.wz))
    # The wrench itself differs now: eq. 4.3 compensates the model of the commanded motion, and
    # the faulty one was (rightly) commanded to stop. Restarted from rest, it must end where the
    # reference is: the push, estimated as on parallel wheels, and F/D (here beyond v_max).
    faulty_platform = IdealPlatform(faulty, 5.0)
    faulty_platform.steer, faulty_platform.speed = np.asarray(beta), np.asarray(speed)
    faulty_platform.follow(c)
    platform.follow(c_ref)
    for _ in range(8000):
        c_ref = reference.step(platform.frame(), DT)
        platform.follow(c_ref)
        c = faulty.step(faulty_platform.frame(), DT)
        faulty_platform.follow(c)
    fx = 5.0 * shrink_fx_parallel(reference.params)
    for cmd in (c, c_ref):
        assert cmd.faults == 0 and cmd.mode == fg.Mode.FORWARD
        assert cmd.estimate.wrench.fx == pytest.approx(fx, rel=1e-4)
        ma = reference.params.motion_assistance
        assert cmd.twist.vx == pytest.approx(min(fx / ma.d_ttf, ma.v_max), rel=0.01)


def test_reset_restores_the_initial_state():
    ctl = fg.Controller()
    drive(ctl, 10.0, 1.0)
    ctl.reset()
    fresh = fg.Controller()
    frame = fg.Frame(np.ones(4) * 0.1, np.zeros(4), np.zeros(4))
    a, b = ctl.step(frame, DT), fresh.step(frame, DT)
    assert a.mode == b.mode == fg.Mode.ROTATION
    np.testing.assert_array_equal(a.estimate.torque_filtered, b.estimate.torque_filtered)


def test_wheels_turning_to_a_new_mode_hold_the_motion():
    # The wheels now reconfigure at rest on a rate-limited trapezoid, the mode waits c_dwell, and
    # motion waits for the MEASURED angles; wheels that never follow are a latched fault (issue
    # 11). So: slow wheels (measured angles lag the set points by 100 ms), then stuck ones.
    ctl = fg.Controller()
    g = ctl.params.geometry
    mc = ctl.params.motion_control
    tau = 0.1
    measured = np.asarray(ctl.last.wheels.steer_angle).copy()  # Mode 3 tangent default
    speed = np.zeros(4)
    rows = []
    for _ in range(2000):
        c = ctl.step(fg.Frame(push_torques(g, measured, 20.0), measured, speed), DT)
        setpoint = np.asarray(c.wheels.steer_angle).copy()
        rows.append((int(c.mode), c.status, c.faults, c.twist.vx, np.abs(c.wheels.wheel_speed).max(),
                     *setpoint, *measured))
        moved = measured + (setpoint - measured) * -math.expm1(-DT / tau)
        speed = np.asarray(c.wheels.wheel_speed) - arm_signed(g) * (moved - measured) / DT / g.wheel_radius
        measured = moved
    h = np.array(rows)
    mode, status, faults, vx, wheel_speed = h[:, 0], h[:, 1].astype(int), h[:, 2], h[:, 3], h[:, 4]
    setpoints, angles = h[:, 5:9], h[:, 9:13]
    assert np.all(faults == 0)
    first = np.argmax(mode == 1)
    assert mode[-1] == 1 and np.all(mode[first:] == 1) and first * DT >= ctl.params.mode_selector.c_dwell
    # the set points turn at most at steer_rate, and land on Mode 1's parallel wheels
    assert np.all(np.abs(np.diff(setpoints, axis=0)) <= mc.steer_rate * DT + 1e-9)
    at_home = np.argmax(np.all(np.abs(setpoints) < 1e-12, axis=1))
    assert at_home > first and (at_home - first) * DT >= math.pi / 4 / mc.steer_rate
    # no motion until the measured angles are within `aligned` of the set points: held, aligning
    arrived = np.argmax(np.all(np.abs(angles) <= mc.aligned, axis=1))
    assert arrived > at_home  # the set points are there first: the wait is for the wheels
    assert np.all(vx[:arrived] == 0.0) and np.all(wheel_speed[:arrived] == 0.0)
    assert np.all(status[first:arrived] & fg.STATUS_ALIGNING)
    assert vx[-1] > 0.1  # then it goes

    # Stuck wheels (the measured angles never leave the tangent default): the set points move,
    # the wheels do not follow, and that is a latched fault; never any motion.
    ctl = fg.Controller()
    beta3 = np.asarray(ctl.last.wheels.steer_angle).copy()
    frame = fg.Frame(push_torques(g, beta3, 20.0), beta3, np.zeros(4))
    commands = [ctl.step(frame, DT) for _ in range(1500)]
    faults = np.array([c.faults for c in commands])
    assert np.any(faults & fg.FAULT_LATCHED) and np.any(faults & fg.FAULT_STEER_TRACKING)
    assert all(c.twist.vx == c.twist.vy == c.twist.wz == 0.0 for c in commands)
    assert all(np.all(np.asarray(c.wheels.wheel_speed) == 0.0) for c in commands)


def test_run_matches_step_by_step():
    rng = np.random.default_rng(5)
    n = 400
    t = np.arange(n) * DT
    torque = rng.normal(scale=0.5, size=(n, 4))
    angle = np.zeros((n, 4))
    speed = np.zeros((n, 4))
    batch = fg.Controller().run(t, torque, angle, speed)
    ctl = fg.Controller()
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0]))  # the batch's own steps, to the last bit
    fx = [ctl.step(fg.Frame(torque[k], angle[k], speed[k]), dt[k]).estimate.wrench.fx for k in range(n)]
    np.testing.assert_allclose(batch["fx"], fx, rtol=0, atol=1e-15)
    assert batch["torque_filtered"].shape == (n, 4)


def test_run_rejects_wrong_shapes():
    with pytest.raises(ValueError, match="steer_angle"):
        fg.Controller().run(np.arange(3.0), np.zeros((3, 4)), np.zeros((3, 3)), np.zeros((3, 4)))


def test_external_wrench_drives_the_tick_while_the_estimate_is_kept():
    """Like the thesis's trials driven by the handle's six-axis sensor (F_APP, T_APP)."""
    ctl = fg.Controller(ideal_params())
    # 3 s, not 0.5 s: from Mode 3 the mode now waits c_dwell and the wheels reconfigure at rest
    # (about 0.8 s) before any motion, and the wheels must follow their commands (issue 11)
    h = drive(ctl, 4.0, 3.0, external=fg.Wrench(fx=9.0))
    c = ctl.last
    assert c.mode == fg.Mode.FORWARD and np.all(h[:, 6] == 0)
    # the estimate is the Bayesian posterior mean, shrunk toward the prior (issue 11), not 4.0
    assert c.wrench.fx == 9.0 and c.estimate.wrench.fx == pytest.approx(4.0 * shrink_fx_parallel(ctl.params), rel=1e-6)
    p = ctl.params.motion_assistance
    assert c.user_twist.vx > 4.0 / p.d_ttf  # driven by 9 N: 4 N could never reach it from rest
    g = ctl.params.geometry
    beta = np.asarray(c.wheels.steer_angle)
    frame = fg.Frame(push_torques(g, beta, 4.0), beta, np.asarray(c.wheels.wheel_speed))
    bad = ctl.step_with_wrench(frame, fg.Wrench(fx=math.nan), DT)
    assert bad.faults & fg.FAULT_WRENCH and bad.twist.vx == 0.0
