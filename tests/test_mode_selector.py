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
    assert hold(forward, fg.Wrench(fx=1.2 * p.c_tf, fy=0.8 * p.c_tf), True, p.c_dwell) == fg.Mode.FORWARD
    assert hold(lateral, fg.Wrench(fx=-0.5, fy=-1.5 * p.c_tf), True, p.c_dwell) == fg.Mode.LATERAL


def test_the_direction_is_taken_once_the_push_has_lasted_c_dwell():
    """At a push's onset the torques cross the dead zone one by one: a first reading that
    looks lateral must not pick Mode 2 for a push that then settles forward."""
    p = fg.ModeSelectorParams()
    sel = selector()
    assert hold(sel, fg.Wrench(fx=0.2, fy=2.0), True, 0.5 * p.c_dwell) == fg.Mode.ROTATION
    assert hold(sel, fg.Wrench(fx=8.0, fy=0.3), True, p.c_dwell) == fg.Mode.FORWARD


def test_force_below_threshold_changes_nothing():
    p = fg.ModeSelectorParams()
    assert hold(selector(), fg.Wrench(fx=0.9 * p.c_tf), True, 1.0) == fg.Mode.ROTATION


def test_no_mode_change_while_moving():
    sel = selector()
    assert hold(sel, fg.Wrench(fx=10.0), False, 1.0) == fg.Mode.ROTATION
    assert sel.step(fg.Wrench(fx=10.0), True, DT) == fg.Mode.FORWARD  # pushed for 1 s already
    p = fg.ModeSelectorParams()
    assert hold(sel, fg.Wrench(), False, 2 * p.c_in) == fg.Mode.FORWARD  # inactive but still rolling
    assert sel.step(fg.Wrench(), True, DT) == fg.Mode.ROTATION


def test_returns_to_mode_3_after_the_inactivity_period_only():
    p = fg.ModeSelectorParams()
    sel = selector()
    hold(sel, fg.Wrench(fy=5.0), True, p.c_dwell)
    assert sel.mode == fg.Mode.LATERAL
    assert hold(sel, fg.Wrench(), True, p.c_in - 0.01) == fg.Mode.LATERAL
    assert hold(sel, fg.Wrench(), True, 0.02) == fg.Mode.ROTATION


def test_a_torque_keeps_the_platform_active():
    p = fg.ModeSelectorParams()
    sel = selector()
    hold(sel, fg.Wrench(fx=5.0), True, p.c_dwell)
    assert hold(sel, fg.Wrench(tz=2 * p.c_tt), True, 3 * p.c_in) == fg.Mode.FORWARD
    assert sel.inactive_time == 0.0
