"""The filters of eq. 4.2 and of the wheel acceleration equal scipy.signal's designs and lfilter."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

import forceguide as fg


def scipy_cheby1(cutoff: float, ripple_db: float, normalise: bool):
    b, a = signal.cheby1(2, ripple_db, cutoff)
    if normalise:
        b = b * a.sum() / b.sum()
    return b, a


@pytest.mark.parametrize("cutoff", [0.01, 0.05, 0.2, 0.7])
@pytest.mark.parametrize("ripple_db", [0.1, 0.5, 1.0, 3.0])
@pytest.mark.parametrize("normalise", [True, False])
def test_cheby1_design_equals_scipy(cutoff, ripple_db, normalise):
    c = fg.design_cheby1_lowpass(cutoff, ripple_db, normalise)
    b, a = scipy_cheby1(cutoff, ripple_db, normalise)
    np.testing.assert_allclose(c.b, b, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(c.a, a, rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("ripple_db", [0.5, 1.0])
def test_even_order_chebyshev_dc_gain_is_the_ripple_floor_unless_normalised(ripple_db):
    raw = fg.design_cheby1_lowpass(0.05, ripple_db, False)
    assert raw.dc_gain() == pytest.approx(10 ** (-ripple_db / 20), rel=1e-12)
    assert fg.design_cheby1_lowpass(0.05, ripple_db, True).dc_gain() == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("cutoff", [0.02, 0.05, 0.3])
def test_butterworth_design_equals_scipy(cutoff):
    c = fg.design_butter_lowpass(cutoff)
    b, a = signal.butter(2, cutoff)
    np.testing.assert_allclose(c.b, b, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(c.a, a, rtol=1e-10, atol=1e-14)


def test_biquad_equals_lfilter_on_random_input():
    rng = np.random.default_rng(7)
    x = rng.normal(size=5000) * 3.0 + 1.0
    for coeffs in (fg.design_cheby1_lowpass(0.05, 0.5, True), fg.design_butter_lowpass(0.05)):
        y = fg.Biquad(coeffs).filter(x)
        np.testing.assert_allclose(y, signal.lfilter(coeffs.b, coeffs.a, x), rtol=0, atol=1e-9)


def test_reset_to_starts_in_steady_state():
    coeffs = fg.design_cheby1_lowpass(0.05, 0.5, True)
    biquad = fg.Biquad(coeffs)
    biquad.reset_to(2.5)
    y = biquad.filter(np.full(200, 2.5))
    np.testing.assert_allclose(y, 2.5, atol=1e-12)


def test_estimator_filters_each_wheel_like_lfilter(geometry):
    """Eq. 4.2 per wheel: the Chebyshev low-pass, exactly as scipy's lfilter."""
    params = fg.WrenchEstimatorParams()
    estimator = fg.WrenchEstimator(geometry, params)
    rng = np.random.default_rng(3)
    n, dt = 2000, 1e-3
    torque = rng.normal(size=(n, 4))
    speed = np.cumsum(rng.normal(size=(n, 4)), axis=0) * 0.01
    angle = np.zeros(4)
    filtered = np.empty((n, 4))
    for k in range(n):
        e = estimator.step(torque[k], angle, speed[k], dt)
        filtered[k] = e.torque_filtered
    b, a = scipy_cheby1(params.torque_cutoff, params.torque_ripple_db, True)
    np.testing.assert_allclose(filtered, signal.lfilter(b, a, torque, axis=0), atol=1e-9)


def test_chassis_acceleration_of_a_commanded_turn(geometry):
    """Eq. 4.3's acceleration comes from the commanded motion: a speed ramp at a in a steady
    turn at w gives, once the filters settle, a_x = a (tangential) and a_y = w v (centripetal,
    in the rotating robot frame)."""
    estimator = fg.WrenchEstimator(geometry, fg.WrenchEstimatorParams())
    dt, accel, w = 1e-3, 0.4, 0.5
    wheels = fg.WheelCommand()
    e = None
    for k in range(3000):
        twist = fg.Twist(vx=accel * k * dt, vy=0.0, wz=w)
        e = estimator.step_with_command(np.zeros(4), np.zeros(4), np.zeros(4), wheels, twist, twist, dt)
    v = accel * 2999 * dt
    assert e.accel.vx == pytest.approx(accel, rel=1e-3)
    assert e.accel.vy == pytest.approx(w * v, rel=1e-2)  # the model lags the command by ~5 ms
    assert e.accel.wz == pytest.approx(0.0, abs=1e-9)


def test_chebyshev_delay_at_the_thesis_cutoff_is_about_six_samples():
    """Group delay at low frequency (architecture guide): ~6 samples, i.e. 6 ms at 1 kHz."""
    c = fg.design_cheby1_lowpass(0.05, 0.5, True)
    x = np.zeros(400)
    x[0] = 1.0
    h = fg.Biquad(c).filter(x)
    centroid = np.sum(np.arange(400) * h) / np.sum(h)  # = group delay at DC
    _, gd = signal.group_delay((c.b, c.a), w=[1e-4])
    assert centroid == pytest.approx(gd[0], abs=1e-3)
    assert 5.0 < centroid < 7.0
