"""The Controller facade as a stream: a push moves the platform; bad frames stop it safely."""
from __future__ import annotations

import math

import numpy as np
import pytest

import forceguide as fg
from conftest import arm_signed

DT = 1e-3


def push_torques(geometry, beta, fx, tz=0.0):
    """Steering torques of a wrench at P balanced by rolling forces (min-norm statics)."""
    b = np.array([[w.axis_x - w.arm_side * w.arm * math.sin(x), w.axis_y + w.arm_side * w.arm * math.cos(x)]
                  for w, x in zip(geometry.wheels, beta)])
    u = np.stack([np.cos(beta), np.sin(beta)], axis=1)
    a = np.vstack([u[:, 0], u[:, 1], b[:, 0] * u[:, 1] - b[:, 1] * u[:, 0]])
    f, *_ = np.linalg.lstsq(a, -np.array([fx, 0.0, tz]), rcond=None)
    return arm_signed(geometry) * f


def drive(controller, fx, seconds, tz=0.0):
    """Closed loop with ideal wheels: measured angles and speeds are last tick's commands, and
    the platform has the mass C_acc was calibrated for: accelerating it, the ground pushes each
    wheel along its rolling direction, a torque arm_side * C_acc * wheel acceleration (eq. 4.3)."""
    g = controller.params.geometry
    c_acc = controller.params.estimator.c_acc
    side = np.array([w.arm_side for w in g.wheels])
    frame = fg.Frame(np.zeros(4), np.asarray(controller.last.wheels.steer_angle), np.zeros(4))
    accel = np.zeros(4)
    history = []
    for _ in range(round(seconds / DT)):
        frame.steer_torque = push_torques(g, np.asarray(frame.steer_angle), fx, tz) + side * c_acc * accel
        previous_speed = np.asarray(frame.wheel_speed).copy()
        c = controller.step(frame, DT)
        history.append((int(c.mode), c.twist.vx, c.twist.vy, c.twist.wz, c.estimate.wrench.fx, c.estimate.wrench.tz))
        frame.steer_angle = c.wheels.steer_angle
        frame.wheel_speed = c.wheels.wheel_speed
        accel = (np.asarray(frame.wheel_speed) - previous_speed) / DT
    return np.array(history)


def test_forward_push_from_rest_goes_to_mode_1_and_approaches_f_over_d():
    ctl = fg.Controller()
    h = drive(ctl, 3.0, 8.0)
    p = ctl.params.motion_assistance
    assert h[0, 0] == 3 and h[-1, 0] == 1
    np.testing.assert_allclose(h[-1, 4], 3.0, rtol=1e-6)  # estimate of the push on parallel wheels
    assert h[-1, 1] == pytest.approx(3.0 / p.d_ttf, rel=0.01)  # 8 s >> M/D = 1.1 s
    assert np.all(h[:, 2] == 0)


def test_hard_push_saturates_at_vymax_and_torque_turns_left():
    ctl = fg.Controller()
    h = drive(ctl, 30.0, 4.0, tz=3.0)
    assert h[-1, 1] == pytest.approx(ctl.params.motion_assistance.v_max)
    assert h[-1, 3] > 0


def test_bad_frame_stops_safely_and_does_not_poison_the_state():
    reference, faulty = fg.Controller(), fg.Controller()
    g = reference.params.geometry
    beta = np.zeros(4)
    torque = push_torques(g, beta, 5.0)
    good = fg.Frame(torque, beta, np.zeros(4))
    for _ in range(300):
        reference.step(good, DT)
        faulty.step(good, DT)
    for bad, flag in ((fg.Frame([math.nan, 0, 0, 0], beta, np.zeros(4)), fg.FAULT_STEER_TORQUE),
                      (fg.Frame(torque, [0, math.inf, 0, 0], np.zeros(4)), fg.FAULT_STEER_ANGLE),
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
    np.testing.assert_allclose(c.estimate.torque_filtered, c_ref.estimate.torque_filtered, rtol=0, atol=0)
    assert c.estimate.wrench.fx == c_ref.estimate.wrench.fx and c.mode == c_ref.mode
    assert all(math.isfinite(v) for v in (c.twist.vx, c.twist.vy, c.twist.wz))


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
    ctl = fg.Controller()
    beta3 = np.asarray(ctl.last.wheels.steer_angle).copy()  # Mode 3 tangent default
    frame = fg.Frame(push_torques(ctl.params.geometry, beta3, 20.0), beta3, np.zeros(4))
    for _ in range(50):
        c = ctl.step(frame, DT)  # measured angles never follow: wheels stuck tangent
    assert c.mode == fg.Mode.FORWARD and c.status & fg.STATUS_ALIGNING
    assert c.twist.vx == 0.0
    np.testing.assert_allclose(c.wheels.steer_angle, 0.0, atol=1e-12)


def test_run_matches_step_by_step():
    rng = np.random.default_rng(5)
    n = 400
    t = np.arange(n) * DT
    torque = rng.normal(scale=0.5, size=(n, 4))
    angle = np.zeros((n, 4))
    speed = np.zeros((n, 4))
    batch = fg.Controller().run(t, torque, angle, speed)
    ctl = fg.Controller()
    fx = [ctl.step(fg.Frame(torque[k], angle[k], speed[k]), DT).estimate.wrench.fx for k in range(n)]
    np.testing.assert_allclose(batch["fx"], fx, rtol=0, atol=1e-15)
    assert batch["torque_filtered"].shape == (n, 4)


def test_run_rejects_wrong_shapes():
    with pytest.raises(ValueError, match="steer_angle"):
        fg.Controller().run(np.arange(3.0), np.zeros((3, 4)), np.zeros((3, 3)), np.zeros((3, 4)))


def test_external_wrench_drives_the_tick_while_the_estimate_is_kept():
    """Like the thesis's trials driven by the handle's six-axis sensor (F_APP, T_APP)."""
    ctl = fg.Controller()
    beta = np.zeros(4)
    frame = fg.Frame(push_torques(ctl.params.geometry, beta, 4.0), beta, np.zeros(4))
    for _ in range(500):
        c = ctl.step_with_wrench(frame, fg.Wrench(fx=9.0), DT)
    assert c.mode == fg.Mode.FORWARD
    assert c.wrench.fx == 9.0 and c.estimate.wrench.fx == pytest.approx(4.0, rel=1e-6)
    p = ctl.params.motion_assistance
    assert c.user_twist.vx > 4.0 / p.d_ttf * (1 - math.exp(-p.d_ttf * 0.4 / p.m_ttf))  # driven by 9 N, not 4 N
    bad = ctl.step_with_wrench(frame, fg.Wrench(fx=math.nan), DT)
    assert bad.faults & fg.FAULT_WRENCH and bad.twist.vx == 0.0
