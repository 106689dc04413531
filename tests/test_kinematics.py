"""Twist <-> ICR <-> wheels: geometry of AZIMUT wheels (contact offset along the axle)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import forceguide as fg
from conftest import contact_points

speed = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
modes = st.sampled_from([fg.Mode.FORWARD, fg.Mode.LATERAL, fg.Mode.ROTATION])
L = 0.2501


def setup():
    g = fg.azimut3_geometry()
    return g, fg.Kinematics(g, fg.KinematicsParams()), fg.Supervisor(g, fg.SupervisorParams())


@settings(max_examples=300, deadline=None)
@given(modes, speed, speed, speed)
def test_round_trip_in_each_mode(mode, vx, vy, wz):
    g, kin, sup = setup()
    twist = sup.constrain(mode, fg.Twist(vx, vy, wz))
    if sup.is_zero(twist):
        return
    wheels = kin.to_wheels(twist, sup.default_steer(mode))
    back = kin.to_twist(wheels.steer_angle, wheels.wheel_speed)
    np.testing.assert_allclose([back.vx, back.vy, back.wz], [twist.vx, twist.vy, twist.wz], atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(speed, speed, speed, st.lists(st.floats(-np.pi / 2, np.pi / 2), min_size=4, max_size=4))
def test_every_axle_passes_through_the_icr_and_the_contact_rolls_without_slip(vx, vy, wz, current):
    g, kin, _ = setup()
    wheels = kin.to_wheels(fg.Twist(vx, vy, wz), current)
    beta = np.asarray(wheels.steer_angle)
    for i, w in enumerate(g.wheels):
        assert w.steer_min - 1e-12 <= beta[i] <= w.steer_max + 1e-12  # the 180 deg range holds
    b = contact_points(g, beta)
    u = np.stack([np.cos(beta), np.sin(beta)], axis=1)
    v_contact = np.stack([vx - wz * b[:, 1], vy + wz * b[:, 0]], axis=1)
    # Rolling without side slip: the contact moves along u, at wheel_speed * radius. (Below
    # min_contact_speed at its axis a wheel keeps its angle by design, so it is not checked.)
    axes = np.array([[w.axis_x, w.axis_y] for w in g.wheels])
    steered = np.hypot(vx - wz * axes[:, 1], vy + wz * axes[:, 0]) >= kin.params.min_contact_speed
    lateral = v_contact[:, 0] * -u[:, 1] + v_contact[:, 1] * u[:, 0]
    np.testing.assert_allclose(lateral[steered], 0, atol=1e-9)
    np.testing.assert_allclose(np.sum(v_contact * u, axis=1), np.asarray(wheels.wheel_speed) * g.wheel_radius, atol=1e-9)
    if abs(wz) > 1e-3:  # the axle line through A_i contains the ICR: (ICR - A_i) . u = 0
        icr = np.array([-vy / wz, vx / wz])
        axes = np.array([[w.axis_x, w.axis_y] for w in g.wheels])
        speed_at_axis = np.hypot(vx - wz * axes[:, 1], vy + wz * axes[:, 0])
        ok = speed_at_axis > 1e-6
        np.testing.assert_allclose(np.sum((icr - axes) * u, axis=1)[ok], 0, atol=1e-7 * (1 + np.abs(icr).max()))


def test_icr_on_the_sphere_has_no_singularity_for_translation():
    icr = fg.icr_from_twist(fg.Twist(0.5, 0.0, 0.0), L)
    assert (icr.z, icr.planar(L)) == (0.0, None)
    np.testing.assert_allclose([icr.x, icr.y, icr.eta], [0.0, 1.0, 0.5])
    rot = fg.icr_from_twist(fg.Twist(0.0, 0.0, 2.0), L)
    np.testing.assert_allclose([rot.x, rot.y, rot.z], [0, 0, 1])
    assert rot.planar(L) == (0.0, 0.0)
    turn = fg.icr_from_twist(fg.Twist(0.4, 0.0, 0.8), L)  # ICR 0.5 m to the left
    np.testing.assert_allclose(turn.planar(L), (0.0, 0.5))


@settings(max_examples=100, deadline=None)
@given(speed, speed, speed)
def test_icr_round_trip(vx, vy, wz):
    back = fg.twist_from_icr(fg.icr_from_twist(fg.Twist(vx, vy, wz), L), L)
    np.testing.assert_allclose([back.vx, back.vy, back.wz], [vx, vy, wz], atol=1e-12)


def test_wheel_flips_instead_of_leaving_its_range():
    g, kin, _ = setup()
    back = kin.to_wheels(fg.Twist(-0.3, 0.0, 0.0), np.zeros(4))  # backward: same angle, negative speed
    np.testing.assert_allclose(back.steer_angle, 0.0, atol=1e-12)
    assert np.all(np.asarray(back.wheel_speed) < 0)
    np.testing.assert_allclose(np.asarray(back.wheel_speed) * g.wheel_radius, -0.3)


def test_default_orientations(geometry):
    sup = fg.Supervisor(geometry, fg.SupervisorParams())
    np.testing.assert_allclose(sup.default_steer(fg.Mode.FORWARD), 0.0)
    # Mode 2: sideways less the margin that keeps the wheels off the hinge's end (90 deg)
    np.testing.assert_allclose(sup.default_steer(fg.Mode.LATERAL), np.pi / 2 - sup.params.mode2_margin)
    beta = sup.default_steer(fg.Mode.ROTATION)
    axes = np.array([[w.axis_x, w.axis_y] for w in geometry.wheels])
    u = np.stack([np.cos(beta), np.sin(beta)], axis=1)
    np.testing.assert_allclose(np.sum(u * axes, axis=1), 0, atol=1e-12)  # tangent: u perpendicular to A_i


def test_supervisor_keeps_the_icr_on_the_mode_line(geometry):
    p = fg.SupervisorParams()
    sup = fg.Supervisor(geometry, p)
    m1 = sup.constrain(fg.Mode.FORWARD, fg.Twist(0.4, 0.3, 2.0))
    assert m1.vy == 0 and abs(m1.wz) == 0.4 / p.mode1_min_turn_radius
    m2 = sup.constrain(fg.Mode.LATERAL, fg.Twist(0.4, -0.3, 0.1))
    axis = np.pi / 2 - p.mode2_margin  # Mode 2 moves along its wheels' direction
    speed = 0.4 * np.cos(axis) - 0.3 * np.sin(axis)
    assert (m2.vx, m2.vy) == pytest.approx((speed * np.cos(axis), speed * np.sin(axis)), abs=1e-12)
    assert m2.wz == pytest.approx(min(0.1, abs(speed) / p.mode2_min_turn_radius))
    m3 = sup.constrain(fg.Mode.ROTATION, fg.Twist(0.4, 0.3, 0.2))
    assert (m3.vx, m3.vy, m3.wz) == (0.0, 0.0, 0.2)
