"""The mode FSM of fig. 4.7."""
from __future__ import annotations

import forceguide as fg

DT = 1e-3


def selector():
    return fg.ModeSelector(fg.ModeSelectorParams())


def hold(sel, wrench, standstill, seconds):
    mode = sel.mode
    for _ in range(round(seconds / DT)):
        mode = sel.step(wrench, standstill, DT)
    return mode


def test_starts_in_mode_3():
    assert selector().mode == fg.Mode.ROTATION


def test_force_above_threshold_selects_mode_by_direction():
    p = fg.ModeSelectorParams()
    forward, lateral = selector(), selector()
    assert forward.step(fg.Wrench(fx=1.2 * p.c_tf, fy=0.8 * p.c_tf), True, DT) == fg.Mode.FORWARD
    assert lateral.step(fg.Wrench(fx=-0.5, fy=-1.5 * p.c_tf), True, DT) == fg.Mode.LATERAL


def test_force_below_threshold_changes_nothing():
    p = fg.ModeSelectorParams()
    assert hold(selector(), fg.Wrench(fx=0.9 * p.c_tf), True, 1.0) == fg.Mode.ROTATION


def test_no_mode_change_while_moving():
    sel = selector()
    assert hold(sel, fg.Wrench(fx=10.0), False, 1.0) == fg.Mode.ROTATION
    assert sel.step(fg.Wrench(fx=10.0), True, DT) == fg.Mode.FORWARD
    p = fg.ModeSelectorParams()
    assert hold(sel, fg.Wrench(), False, 2 * p.c_in) == fg.Mode.FORWARD  # inactive but still rolling
    assert sel.step(fg.Wrench(), True, DT) == fg.Mode.ROTATION


def test_returns_to_mode_3_after_the_inactivity_period_only():
    p = fg.ModeSelectorParams()
    sel = selector()
    sel.step(fg.Wrench(fy=5.0), True, DT)
    assert sel.mode == fg.Mode.LATERAL
    assert hold(sel, fg.Wrench(), True, p.c_in - 0.01) == fg.Mode.LATERAL
    assert hold(sel, fg.Wrench(), True, 0.02) == fg.Mode.ROTATION


def test_a_torque_keeps_the_platform_active():
    p = fg.ModeSelectorParams()
    sel = selector()
    sel.step(fg.Wrench(fx=5.0), True, DT)
    assert hold(sel, fg.Wrench(tz=2 * p.c_tt), True, 3 * p.c_in) == fg.Mode.FORWARD
    assert sel.inactive_time == 0.0
