"""The compliance-aware statics G(beta, rho) and the estimator that inverts it (issue 11).

Expectations are derived here, independently of the core: the compliance model is solved with
numpy from its definition (four contacts, stiffness k along the rolling direction and rho k along
the axle), and the thesis's statics (rho = 0) from the rigid-body balance.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import forceguide as fg
from conftest import arm_signed, contact_points

MODE1 = np.zeros(4)
MODE2 = np.full(4, math.radians(88.0))


def mode3(geometry) -> np.ndarray:
    return np.asarray(fg.Supervisor(geometry, fg.SupervisorParams()).default_steer(fg.Mode.ROTATION))


def turn(geometry, radius: float) -> np.ndarray:
    """Steering angles for a Mode-1 turn about the ICR (0, radius), in the [-90, 90] deg range."""
    beta = []
    for w in geometry.wheels:
        b = math.atan2(w.axis_x, -(w.axis_y - radius))  # the axis's velocity, perpendicular to ICR->A
        b = math.remainder(b, math.pi)
        beta.append(b)
    return np.array(beta)


def compliance_forces(geometry, beta: np.ndarray, rho: float, wrench: np.ndarray) -> np.ndarray:
    """Rolling forces by displacement: find d with K d = w (K from each contact's springs, built
    point by point), then f_i = -k u_i . v_i(d) with v_i(d) the displacement of contact i."""
    b = contact_points(geometry, beta)
    k = 1.0
    stiffness = np.zeros((3, 3))
    jac = []
    for i in range(4):
        j = np.array([[1.0, 0.0, -b[i, 1]], [0.0, 1.0, b[i, 0]]])  # contact displacement per d
        u = np.array([math.cos(beta[i]), math.sin(beta[i])])
        n = np.array([-u[1], u[0]])
        spring = k * np.outer(u, u) + rho * k * np.outer(n, n)
        stiffness += j.T @ spring @ j
        jac.append((j, u))
    d = np.linalg.solve(stiffness, wrench)
    return np.array([-k * u @ (j @ d) for j, u in jac])


@pytest.mark.parametrize("rho", [0.5, 2.0, 7.0])
@pytest.mark.parametrize("which", ["mode1", "mode2", "mode3", "turn1", "turn05"])
def test_g_is_the_compliance_model(geometry, rho, which):
    beta = {"mode1": MODE1, "mode2": MODE2, "mode3": mode3(geometry),
            "turn1": turn(geometry, 1.0), "turn05": turn(geometry, 0.5)}[which]
    g = fg.statics_matrix(geometry, beta, rho)
    for w in np.eye(3):
        np.testing.assert_allclose(g @ w, compliance_forces(geometry, beta, rho, w), atol=1e-12)


def test_rho_zero_is_the_thesis(geometry):
    """At rho = 0 the rolling forces carry every wrench they can (steered wheels: all three), and
    the thesis's statics recovers it from them."""
    beta = turn(geometry, 0.8)
    g = fg.statics_matrix(geometry, beta, 0.0)
    w = np.array([7.0, -2.0, 1.5])
    f = g @ w
    torques = arm_signed(geometry) * f
    est = fg.wrench_from_steer_torques(geometry, torques, beta)
    np.testing.assert_allclose([est.fx, est.fy, est.tz], w, atol=1e-9)


def test_parallel_wheels_do_not_see_a_lateral_push(geometry):
    g = fg.statics_matrix(geometry, MODE1, 2.0)
    np.testing.assert_allclose(g[:, 1], 0.0, atol=1e-12)
    assert np.all(np.abs(g[:, 0]) > 0.1)  # fx: every wheel takes a share


def _settled_estimate(geometry, params, beta, wrench, steps=1500):
    """The estimator under the constant torques G(beta, rho) w would make, at rest."""
    g = fg.statics_matrix(geometry, beta, params.rho)
    torques = arm_signed(geometry) * (g @ wrench)
    est = fg.WrenchEstimator(geometry, params)
    e = None
    for _ in range(steps):
        e = est.step(torques, beta, np.zeros(4), 1e-3)
    return e


@pytest.mark.parametrize("which, seen", [
    ("mode1", {"fx", "tz"}), ("mode2", {"fy", "tz"}), ("mode3", {"fx", "fy", "tz"}),
    ("turn1", {"fx", "tz"}),
])
def test_estimate_inverts_g_where_it_is_observable(geometry, which, seen):
    beta = {"mode1": MODE1, "mode2": MODE2, "mode3": mode3(geometry), "turn1": turn(geometry, 1.0)}[which]
    params = fg.WrenchEstimatorParams()
    params.t_dz = 0.0
    # the push has no component the wheels cannot see (one would leak into the others through
    # what little of it they do see: a forward push in Mode 2 reads 6 % of itself as fy)
    w = np.array([8.0 if "fx" in seen else 0.0, -5.0 if "fy" in seen else 0.0, 1.2])
    e = _settled_estimate(geometry, params, beta, w)
    bits = {"fx": fg.AXIS_FX, "fy": fg.AXIS_FY, "tz": fg.AXIS_TZ}
    got = {name for name, bit in bits.items() if e.observable & bit}
    assert got == seen
    values = {"fx": e.wrench.fx, "fy": e.wrench.fy, "tz": e.wrench.tz}
    for k, name in enumerate(("fx", "fy", "tz")):
        if name in seen:
            # the prior shrinks by 1 / (1 + s^2 / (sigma^2 / prior^2)): below 1 % here
            assert values[name] == pytest.approx(w[k], rel=0.02, abs=0.05), name
        else:
            assert values[name] == 0.0, f"{name} is unknown, never a guess"


def test_resolution_and_std_follow_the_geometry(geometry):
    params = fg.WrenchEstimatorParams()
    e = _settled_estimate(geometry, params, MODE1, np.array([5.0, 0.0, 0.0]), steps=20)
    assert e.resolution.fy == pytest.approx(0.0, abs=1e-9)  # keeps its prior variance
    assert e.std.fy == pytest.approx(params.prior_force, rel=1e-9)
    assert e.resolution.fx > 0.99 and e.std.fx < 0.1 * params.prior_force


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([0.0, 1.0, -1.0, 1e300, -1e300, 1.7e308, math.nan, math.inf]),
                          st.integers(0, 11)), min_size=1, max_size=30))
# found by hypothesis: a first frame's absurd angle wrapped to a legal one the wheel was not at;
# while the wheels reconfigured the estimate read a 2 N push and chose Mode 2 (the mode selector
# now sees no push while they reconfigure)
@example(sequence=[(1.7e308, 4)])
def test_no_input_leaves_the_controller_deaf_or_non_finite(sequence):
    """Any sequence of frames with extreme, NaN or infinite readings: every Command stays finite,
    and afterwards a push at rest in Mode 3 is estimated as if nothing had happened."""
    geometry = fg.azimut3_geometry()
    c = fg.Controller()
    beta = mode3(geometry)
    for value, slot in sequence:
        torque, angle, speed = np.zeros(4), beta.copy(), np.zeros(4)
        [torque, angle, speed][slot // 4][slot % 4] = value
        cmd = c.step(fg.Frame(torque, angle, speed), 1e-3)
        for v in (cmd.twist.vx, cmd.twist.vy, cmd.twist.wz, cmd.estimate.wrench.fx,
                  cmd.estimate.wrench.fy, cmd.estimate.wrench.tz, *cmd.wheels.wheel_speed,
                  *cmd.wheels.steer_angle):
            assert math.isfinite(v)
    params = fg.WrenchEstimatorParams()
    g = fg.statics_matrix(geometry, beta, params.rho)
    torques = arm_signed(geometry) * (g @ np.array([0.0, 0.0, 1.0]))  # a 1 N m couple
    cmd = None
    for _ in range(1500):
        cmd = c.step(fg.Frame(torques, beta, np.zeros(4)), 1e-3)
    assert cmd.estimate.wrench.tz == pytest.approx(1.0, rel=0.05)
