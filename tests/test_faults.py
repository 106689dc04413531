"""Fault injection (forceguide.sim.faults) and what the controller does with each fault, in the
closed loop of the corridor: named, stopped, no collision (issue 13)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import forceguide as fg
from forceguide.experiments import corridor
from forceguide.sim.faults import KINDS, Fault, FaultInjector, parse_fault


def test_a_fault_spec_reads_kind_start_duration_value_and_wheel():
    f = parse_fault("torque_bias@2.5+1.5=-0.8/3")
    assert (f.kind, f.start, f.duration, f.value, f.wheel) == ("torque_bias", 2.5, 1.5, -0.8, 3)
    g = parse_fault("laser_blind@3")
    assert (g.start, g.duration, g.wheel, g.value) == (3.0, math.inf, 0, None)
    assert parse_fault("laser_inf@1").amount == 0.5  # the kind's default


@pytest.mark.parametrize("bad, named", [("laser_blnd@3", "unknown fault kind"), ("torque_bias", "expected KIND@START"),
                                        ("torque_bias@2/7", "expected KIND@START"),
                                        ("laser_inf@1=1.5", "fraction"), ("torque_bias@nan", "expected KIND@START"), ("torque_bias@-1", "start")])
def test_a_bad_fault_spec_names_the_text_and_the_reason(bad, named):
    with pytest.raises(ValueError, match=named):
        parse_fault(bad)


def test_each_kind_changes_what_the_controller_receives_only_while_active():
    torque, angle, speed = [0.1, 0.2, 0.3, 0.4], [0.0] * 4, [1.0] * 4
    inj = FaultInjector([Fault("torque_stuck", 1.0, wheel=2), Fault("torque_bias", 1.0, value=0.5, wheel=0),
                         Fault("speed_glitch", 1.0, value=100.0, wheel=1), Fault("wheel_stall", 1.0, wheel=3)])
    assert inj.frame(0.5, torque, angle, speed) == (torque, angle, speed)
    t1, _, s1 = inj.frame(1.0, torque, angle, speed)
    assert t1 == [0.6, 0.2, 0.3, 0.4] and s1 == [1.0, 101.0, 1.0, 1.0]
    t2, _, s2 = inj.frame(1.001, [0.0, 0.9, 0.9, 0.9], angle, speed)
    assert t2[2] == 0.3 and s2 == speed  # held at its value at the start; a glitch is one sample
    assert inj.command(1.0, [1.0] * 4) == [1.0, 1.0, 1.0, 0.0]
    ranges = np.full(10, 2.0)
    assert np.all(np.isinf(FaultInjector([Fault("laser_blind", 0.0)]).scan(0.1, ranges)))
    assert FaultInjector([Fault("laser_dropout", 0.0, duration=1.0)]).scan(0.5, ranges) is None
    assert FaultInjector([Fault("laser_dropout", 0.0, duration=1.0)]).scan(1.5, ranges) is ranges
    jitter = FaultInjector([Fault("dt_jitter", 0.0, value=0.5)], seed=3)
    dts = np.array([jitter.dt(0.0, 1e-3) for _ in range(1000)])
    assert dts.min() >= 0.5e-3 and dts.max() <= 1.5e-3 and dts.std() > 1e-4
    assert set(KINDS) >= {"laser_dropout", "torque_stuck", "wheel_stall"}


def _run(fault: str):
    return corridor.simulate(layout=1, seed=0, faults=[fault], time_limit=6.0, way_check=False).summary


# Issue 13: a detectable fault gives a zero command within 100 ms (a safe stop, not a ramp).
@pytest.mark.parametrize("fault, flag, detect_within", [
    ("laser_blind@3", "laser", 0.1),                # the next scan (10 Hz) is rejected
    ("torque_stuck@3/2", "steer_torque_stuck", 0.102),  # monitor.torque_stuck_time
    ("torque_bias@3=1.0/1", "steer_torque_residual", 0.1),   # the statics residual, 4-5 N
    ("torque_bias@3=-1.5/3", "steer_torque_residual", 0.1),
    ("wheel_stall@3/1", "latched", 0.1),             # implausible speeds, then the residual
])
def test_a_fault_in_the_closed_loop_is_named_and_stops_the_platform_without_a_collision(fault, flag, detect_within):
    s = _run(fault)
    report = s["fault"]
    assert report["moving_at_onset"]
    assert s["outcome"] != "collided"
    assert flag in report["flags"], report
    assert report["fault_to_flag_s"] is not None and report["fault_to_flag_s"] <= detect_within, report
    assert report["fault_to_stop_s"] is not None and report["fault_to_stop_s"] <= detect_within, report


def test_a_biased_sensor_whose_fake_push_keeps_the_platform_jolting_is_still_named_and_stopped():
    """Random corridor 36521 (seed 1, walker, encoder noise), 1 N m on wheel 1 during a turn: the
    fake push swings the command so the Controller's jerk test says "the chassis rings" tick
    after tick, and the statics misfit (4-5 N) stayed under the jolt's 12 N bound for 1.31 s.
    A jolt's misfit is over within monitor.statics_ring_time; this one outlasts it."""
    from forceguide.experiments.sweep_trials import _random_corridor
    from forceguide.sim import SimParams

    s = corridor.simulate(layout=_random_corridor(36521), seed=1, person="walker", faults=["torque_bias@3=1.0/1"],
                          sim=SimParams().with_sensor_noise(), time_limit=5.0, way_check=False).summary
    report = s["fault"]
    assert report["moving_at_onset"] and s["outcome"] != "collided"
    assert "steer_torque_residual" in report["flags"], report
    p = fg.load_config().to_params().monitor
    bound = p.statics_ring_time + p.statics_residual_time + 0.01  # the ringing's, then the usual timer
    assert report["fault_to_stop_s"] is not None and report["fault_to_stop_s"] <= bound, report


def test_the_adversarial_pusher_shoves_toward_the_boxes_and_jerks_yet_nothing_is_hit():
    s = corridor.simulate(layout=14, seed=1, person="adversarial", time_limit=12.0, way_check=False).summary
    assert s["person"] == "adversarial"
    assert s["pusher"]["jerks"] >= 2
    assert s["outcome"] != "collided" and s["min_clearance_any"] > 0.0
    assert s["distance_travelled"] > 1.0  # it did drive the platform into the course


def test_a_jerked_handle_is_no_torque_sensor_fault():
    """The adversarial pusher's jerks misfit the statics beyond statics_residual_max for longer
    than statics_residual_time while the chassis rings (random corridor 306: 4.2 N, 83 ms beyond
    2.5 N): healthy sensors, so no fault is named and the run is not stopped for one (the
    monitor's bound is statics_residual_jolt_max while the Controller's jerk test says the
    chassis rings). (Corridor 301, which showed 7 N before issue 12's session 7, now meets its
    jerks where they misfit by 2.2 N at most: no test of the rule any more.)"""
    from forceguide.experiments.sweep_trials import _random_corridor

    result = corridor.simulate(layout=_random_corridor(306), seed=0, person="adversarial",
                               time_limit=30.0, way_check=False)
    assert result.summary["pusher"]["jerks"] >= 2
    # the misfit is there: beyond the usual bound for longer than its timer (it would latch)
    monitor = fg.load_config().to_params().monitor
    over = result.log.residual > monitor.statics_residual_max
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate(([0], over.astype(int), [0])))))[::2]
    assert runs.size and runs.max() * 1e-3 > monitor.statics_residual_time
    assert not np.any(result.log.faults & fg.FAULT_STEER_TORQUE_RESIDUAL)
