"""The virtual mass-damper of eqs. 4.18-4.19 against its closed form and scipy's ZOH."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

import forceguide as fg


def run(mode, wrench, dt, n, **overrides):
    p = fg.MotionAssistanceParams()
    p.v_max, p.w_max = 100.0, 100.0  # no saturation unless asked (the largest valid limits)
    for k, v in overrides.items():
        setattr(p, k, v)
    ma = fg.MotionAssistance(p)
    out = np.array([[t.vx, t.vy, t.wz] for t in (ma.step(mode, wrench, dt) for _ in range(n))])
    return p, out


@pytest.mark.parametrize("dt", [1e-3, 0.05, 0.5, 3.0])  # 3 s >> M/D = 1.1 s: must stay exact and stable
def test_translation_step_response_is_the_closed_form(dt):
    force = 12.0
    p, out = run(fg.Mode.FORWARD, fg.Wrench(fx=force), dt, 40)
    t = dt * np.arange(1, 41)
    expected = force / p.d_ttf * (1 - np.exp(-p.d_ttf * t / p.m_ttf))
    np.testing.assert_allclose(out[:, 0], expected, rtol=1e-12, atol=1e-14)
    assert np.all(np.diff(out[:, 0]) >= 0) and out[-1, 0] <= force / p.d_ttf * (1 + 1e-12)  # no overshoot


def test_rotation_step_response_is_the_closed_form():
    torque, dt = 6.0, 0.01
    p, out = run(fg.Mode.ROTATION, fg.Wrench(tz=torque), dt, 300)
    t = dt * np.arange(1, 301)
    np.testing.assert_allclose(out[:, 2], torque / p.d_rtf * (1 - np.exp(-p.d_rtf * t / p.j_rtf)), rtol=1e-12)


@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")  # cont2discrete's leading ~0 of num
def test_equals_scipy_zero_order_hold_on_a_random_force():
    rng = np.random.default_rng(11)
    dt, n = 0.02, 500
    force = rng.normal(scale=10.0, size=n)
    p = fg.MotionAssistanceParams()
    p.v_max = 100.0
    ma = fg.MotionAssistance(p)
    v = np.array([ma.step(fg.Mode.FORWARD, fg.Wrench(fx=f), dt).vx for f in force])
    num, den, dt_out = signal.cont2discrete(([1.0], [p.m_ttf, p.d_ttf]), dt, method="zoh")
    # Our v[k] is the state after applying force[k] over one dt: scipy's output one sample later.
    _, y = signal.dlsim((num, den, dt_out), force)
    np.testing.assert_allclose(v[:-1], y[1:, 0], rtol=1e-9, atol=1e-12)


def test_pure_mass_integrates():
    _, out = run(fg.Mode.FORWARD, fg.Wrench(fx=5.0), 0.1, 10, d_ttf=1e-15)  # 0 is invalid
    np.testing.assert_allclose(out[:, 0], 5.0 * 0.1 * np.arange(1, 11) / 10.0, rtol=1e-12)


def test_higher_mass_gives_a_slower_response():
    _, light = run(fg.Mode.FORWARD, fg.Wrench(fx=5.0), 0.01, 50, m_ttf=5.0)
    _, heavy = run(fg.Mode.FORWARD, fg.Wrench(fx=5.0), 0.01, 50, m_ttf=20.0)
    assert np.all(heavy[:, 0] < light[:, 0])


def test_mode_decides_which_velocity_moves():
    w = fg.Wrench(fx=10.0, fy=-8.0, tz=3.0)
    _, m1 = run(fg.Mode.FORWARD, w, 0.01, 10)
    _, m2 = run(fg.Mode.LATERAL, w, 0.01, 10)
    _, m3 = run(fg.Mode.ROTATION, w, 0.01, 10)
    assert np.all(m1[:, 0] > 0) and np.all(m1[:, 1] == 0) and np.all(m1[:, 2] > 0)
    assert np.all(m2[:, 0] == 0) and np.all(m2[:, 1] < 0) and np.all(m2[:, 2] > 0)
    assert np.all(m3[:, 0] == 0) and np.all(m3[:, 1] == 0) and np.all(m3[:, 2] > 0)


def test_saturation_without_windup():
    p = fg.MotionAssistanceParams()  # v_max = Vymax = 0.5 m/s
    ma = fg.MotionAssistance(p)
    for _ in range(5000):  # a long, hard push: 40 N would reach 4.4 m/s unbounded
        twist = ma.step(fg.Mode.FORWARD, fg.Wrench(fx=40.0), 1e-3)
    assert twist.vx == pytest.approx(p.v_max) and ma.saturated
    released = ma.step(fg.Mode.FORWARD, fg.Wrench(), 1e-3).vx
    assert released == pytest.approx(p.v_max * np.exp(-p.d_ttf * 1e-3 / p.m_ttf), rel=1e-12)
