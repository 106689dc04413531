"""The applied wrench from steering torques (eqs. 4.5-4.17), against rigid-body statics."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import forceguide as fg
from conftest import arm_signed, contact_points

finite = st.floats(min_value=-20.0, max_value=20.0, allow_nan=False)
angles = st.lists(st.floats(min_value=-np.pi / 2, max_value=np.pi / 2), min_size=4, max_size=4)
torques = st.lists(finite, min_size=4, max_size=4)


def balance(geometry, beta, fx, fy, tz):
    """Rolling forces f_i (ground on wheel) balancing a wrench at P, by least squares on the
    chassis's equilibrium F + sum f_i u_i = 0, T + sum (B_i x f_i u_i)_z = 0; and its residual."""
    b = contact_points(geometry, beta)
    u = np.stack([np.cos(beta), np.sin(beta)], axis=1)
    a = np.vstack([u[:, 0], u[:, 1], b[:, 0] * u[:, 1] - b[:, 1] * u[:, 0]])
    f, *_ = np.linalg.lstsq(a, -np.array([fx, fy, tz]), rcond=None)
    return f, a @ f + np.array([fx, fy, tz])


def steer_torques(geometry, rolling_force):
    """Moment balance of each wheel about its steering axis: tau_i = arm_side*arm*f_i."""
    return arm_signed(geometry) * rolling_force


def estimate(geometry, torque, beta):
    w = fg.wrench_from_steer_torques(geometry, torque, beta)
    return np.array([w.fx, w.fy, w.tz])


def test_forward_push_with_parallel_wheels_gives_the_force_and_no_torque(geometry):
    beta = np.zeros(4)
    f = np.full(4, -20.0 / 4)  # the ground holds each wheel back equally
    np.testing.assert_allclose(estimate(geometry, steer_torques(geometry, f), beta), [20.0, 0, 0], atol=1e-12)


def test_pure_couple_gives_torque_and_no_force(geometry):
    beta = np.zeros(4)
    f, residual = balance(geometry, beta, 0.0, 0.0, 6.0)
    np.testing.assert_allclose(residual, 0, atol=1e-12)
    np.testing.assert_allclose(estimate(geometry, steer_torques(geometry, f), beta), [0, 0, 6.0], atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(angles, finite, finite, finite)
def test_any_wrench_the_rolling_forces_can_carry_is_recovered(geometry_beta, fx, fy, tz):
    geometry = fg.azimut3_geometry()
    beta = np.array(geometry_beta)
    f, residual = balance(geometry, beta, fx, fy, tz)
    if np.linalg.norm(residual) > 1e-9:  # e.g. a lateral push on parallel wheels: carried by friction
        return
    np.testing.assert_allclose(estimate(geometry, steer_torques(geometry, f), beta), [fx, fy, tz], atol=1e-9)


def test_mode3_orientation_observes_every_direction(geometry):
    """With wheels tangent to the circle through the axes, the rolling forces span all 3 DOF."""
    beta = fg.Supervisor(geometry, fg.SupervisorParams()).default_steer(fg.Mode.ROTATION)
    for wrench in ([10, 0, 0], [0, 10, 0], [0, 0, 3], [4, -7, 1.5]):
        f, residual = balance(geometry, beta, *wrench)
        np.testing.assert_allclose(residual, 0, atol=1e-9)
        np.testing.assert_allclose(estimate(geometry, steer_torques(geometry, f), beta), wrench, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(angles, torques)
def test_mirror_symmetry(geometry_beta, torque):
    """Mirroring the platform about x swaps FL<->FR and RL<->RR, negates angles and torques
    (the arm flips side): fx stays, fy and tz change sign."""
    geometry = fg.azimut3_geometry()
    beta, torque = np.array(geometry_beta), np.array(torque)
    mirror = [3, 2, 1, 0]
    w = estimate(geometry, torque, beta)
    w_mirror = estimate(geometry, -torque[mirror], -beta[mirror])
    np.testing.assert_allclose(w_mirror, [w[0], -w[1], -w[2]], atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(angles, torques, torques, finite)
def test_statics_are_linear_in_the_torques(geometry_beta, t1, t2, scale):
    geometry = fg.azimut3_geometry()
    beta, t1, t2 = np.array(geometry_beta), np.array(t1), np.array(t2)
    lhs = estimate(geometry, scale * t1 + t2, beta)
    rhs = scale * estimate(geometry, t1, beta) + estimate(geometry, t2, beta)
    np.testing.assert_allclose(lhs, rhs, atol=1e-9 * (1 + abs(scale)) * 50)


@settings(max_examples=30, deadline=None)
@given(st.lists(finite, min_size=8, max_size=8), finite)
def test_whole_estimator_is_linear_without_dead_zone(pair, scale):
    """Filters and statics are linear; only the dead zone (eq. 4.4) is not: set T_dz = 0."""
    geometry = fg.azimut3_geometry()
    params = fg.WrenchEstimatorParams()
    params.t_dz = 0.0
    rng = np.random.default_rng(abs(hash(tuple(pair))) % 2**32)
    seq1 = rng.normal(size=(50, 4)) + np.array(pair[:4])
    seq2 = rng.normal(size=(50, 4)) + np.array(pair[4:])
    beta = np.array([0.1, -0.3, 0.2, 0.0])

    def run(seq):
        est = fg.WrenchEstimator(geometry, params)
        out = [est.step(row, beta, np.zeros(4), 1e-3).wrench for row in seq]
        return np.array([[w.fx, w.fy, w.tz] for w in out])

    np.testing.assert_allclose(run(scale * seq1 + seq2), scale * run(seq1) + run(seq2), atol=1e-8 * (1 + abs(scale)))


def test_dead_zone_zeroes_small_torques(geometry):
    params = fg.WrenchEstimatorParams()
    est = fg.WrenchEstimator(geometry, params)
    small = np.full(4, 0.9 * (1.0 - params.t_dz_blend) * params.t_dz)  # below the blended edge
    for _ in range(500):
        e = est.step(small, np.zeros(4), np.zeros(4), 1e-3)
    np.testing.assert_allclose(e.torque_filtered, small, rtol=1e-6)
    assert np.all(e.torque_net == 0.0)
    assert (e.wrench.fx, e.wrench.fy, e.wrench.tz) == (0.0, 0.0, 0.0)


def test_inertial_compensation_cancels_self_acceleration(geometry):
    """Eq. 4.3: the platform accelerating itself makes the ground push each wheel forward by
    m_i r phi_ddot, a steering torque arm_side*L_arm*m_i*r*phi_ddot = arm_side*C_acc*phi_ddot.
    With C_acc matching, the estimate of that 'push' vanishes; without, it reads -m a."""
    params = fg.WrenchEstimatorParams()
    dt, accel = 1e-3, 4.0  # rad/s^2 on every wheel
    n = 600
    speed = accel * dt * np.arange(n)[:, None] * np.ones(4)
    torque = arm_signed(geometry) / np.array([w.arm for w in geometry.wheels]) * params.c_acc * accel
    torque = np.tile(torque, (n, 1))

    def final(c_acc):
        p = fg.WrenchEstimatorParams()
        p.c_acc = c_acc
        p.load_fight = p.creep_damping = 0.0  # the torques above are rigid drives' and steering's
        est = fg.WrenchEstimator(geometry, p)
        for k in range(n):
            e = est.step(torque[k], np.zeros(4), speed[k], dt)
        return e.wrench

    compensated = final(params.c_acc)
    assert abs(compensated.fx) < 1e-6 and abs(compensated.tz) < 1e-6
    uncompensated = final(0.0)
    arm = geometry.wheels[0].arm
    # -sum f_i with f_i = C_acc*accel/arm: the platform's own inertia read as a backward push,
    # less the Bayesian estimate's shrinkage toward its prior: with parallel wheels fx puts a
    # quarter on each wheel, ||G e_x||^2 = 1/4, and the estimate is s2 / (s2 + sigma^2 / prior^2).
    s2 = 0.25
    shrink = s2 / (s2 + (params.force_noise / params.prior_force) ** 2)
    assert uncompensated.fx == pytest.approx(-4 * params.c_acc * accel / arm * shrink, rel=1e-6)
